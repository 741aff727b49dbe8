file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(imualign main.cpp ${command_sources})
target_include_directories(imualign PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imualign PRIVATE imualign::report imualign::io imualign::pipeline imualign::simulation
                                       imualign::stats imualign::sweep CLI11::CLI11)
imualign_set_warnings(imualign)
imualign_unity(imualign)
# The binary sits at build/imualign, the path the README and scripts use.
set_target_properties(imualign PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
