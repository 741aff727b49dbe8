# The subcommands are an object library (every self-registering command object must be linked, which a static
# library would not guarantee), so that they compile while the libraries still build (CMAKE_OPTIMIZE_DEPENDENCIES,
# top-level CMakeLists.txt); only main.cpp and the link wait for every library.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_library(imualign_commands OBJECT ${command_sources})
target_include_directories(imualign_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imualign_commands PUBLIC imualign::report imualign::io imualign::pipeline imualign::simulation
                                               imualign::stats imualign::sweep CLI11::CLI11)
imualign_set_warnings(imualign_commands)
imualign_unity(imualign_commands)

add_executable(imualign main.cpp)
target_link_libraries(imualign PRIVATE imualign_commands)
imualign_set_warnings(imualign)
# The binary sits at build/imualign, the path the README and scripts use.
set_target_properties(imualign PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
