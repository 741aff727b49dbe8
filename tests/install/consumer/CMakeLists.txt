# A downstream project: find_package(imualign) from an installed tree and link a stage.
cmake_minimum_required(VERSION 3.22)
project(imualign_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(imualign REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE imualign::evaluation)
