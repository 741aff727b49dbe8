# One libFuzzer executable per tests/fuzz/fuzz_*.cpp (see lib/cmake/ImualignFuzzing.cmake and scripts/fuzz).
# Every harness links the readers of io and formats; `imualign_fuzzers` builds them all.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
add_custom_target(imualign_fuzzers)
foreach(source ${fuzz_sources})
  get_filename_component(target ${source} NAME_WE)
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE imualign::io imualign::formats)
  if(target MATCHES "^fuzz_(sweep_results|angles_table)$")  # the report's readers live in report/
    target_link_libraries(${target} PRIVATE imualign::report)
  endif()
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${target} PRIVATE IMUALIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  imualign_set_warnings(${target})
  add_dependencies(imualign_fuzzers ${target})
endforeach()
