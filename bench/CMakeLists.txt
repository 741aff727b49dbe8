file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${bench_sources})
  get_filename_component(base ${source} NAME_WE)
  add_executable(${base} ${source})
  target_link_libraries(${base} PRIVATE imualign::io imualign::pipeline imualign::simulation imualign::orientation benchmark::benchmark
                                        benchmark::benchmark_main)
  imualign_set_warnings(${base})
  set_target_properties(${base} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
