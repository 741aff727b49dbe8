include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
get_property(stages GLOBAL PROPERTY IMUALIGN_STAGES)
install(TARGETS ${stages} EXPORT imualignTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS imualign RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY lib/imualign DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(EXPORT imualignTargets NAMESPACE imualign:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imualign)
configure_package_config_file(lib/cmake/imualignConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/imualignConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imualign)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/imualignConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imualignConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/imualignConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imualign)
# Configuration the binary finds beside itself (report/paper_values.cpp looks in ../share/imualign).
install(FILES config/paper-values.yaml config/analysis.yaml config/pipeline-defaults.yaml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/imualign)
