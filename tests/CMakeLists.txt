file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(imualign_test_support ${support_sources})
target_include_directories(imualign_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imualign_test_support PUBLIC imualign::geometry GTest::gtest GTest::gmock)
target_compile_definitions(imualign_test_support PUBLIC IMUALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
imualign_set_warnings(imualign_test_support)

imualign_tests(core LIBS imualign::core)
imualign_tests(formats LIBS imualign::formats PkgConfig::MATIO)
imualign_tests(geometry LIBS imualign::geometry imualign::simulation)
imualign_tests(calibration LIBS imualign::calibration imualign::simulation)
imualign_tests(orientation LIBS imualign::orientation imualign::simulation imualign::formats)
imualign_tests(models LIBS imualign::models imualign::simulation)
imualign_tests(evaluation LIBS imualign::evaluation)
imualign_tests(simulation LIBS imualign::simulation)
imualign_tests(stats LIBS imualign::stats imualign::io)
imualign_tests(pipeline LIBS imualign::pipeline imualign::simulation imualign::io)
imualign_tests(io LIBS imualign::io)
imualign_tests(report LIBS imualign::report)
imualign_tests(cli LIBS imualign::io PkgConfig::MATIO)
imualign_tests(sweep LIBS imualign::io imualign::sweep)

# cmake --install and find_package(imualign) work for a downstream project.
# The consumer is built with this build's compiler and flags (a sanitized build's libraries need the sanitizer
# runtime at link time).
add_test(NAME install/find_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install/find_package PROPERTIES ENVIRONMENT
  "IMUALIGN_CONSUMER_CXX=${CMAKE_CXX_COMPILER};IMUALIGN_CONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS};IMUALIGN_CONSUMER_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
