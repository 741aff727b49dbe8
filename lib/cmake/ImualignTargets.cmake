# One warnings function for every target of the project.
function(imualign_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  # GCC 12's libstdc++ raises false -Wrestrict warnings inside std::string concatenation at -O2
  # (GCC bug 105329, fixed in GCC 13); they say nothing about our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(IMUALIGN_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Unity build of the libraries and the app: each target's files compiled in batches of 8 as one translation unit,
# so the standard, Eigen and fmt headers and the Eigen decompositions are parsed and instantiated once per batch
# instead of once per file (about half the compile time of a clean build, BENCHMARKS.md "Round 2, fourth part").
# scripts/setup turns it on for the Release build; the sanitizer and fuzz builds compile file by file, so CI still
# proves that every file compiles on its own. Tests are one file per executable either way.
option(IMUALIGN_UNITY_BUILD "Compile the libraries' and the app's files in batches (faster clean builds)" OFF)
set(IMUALIGN_UNITY_BATCH_SIZE 8)

# imualign_unity(target): the unity-build properties above, when IMUALIGN_UNITY_BUILD is on.
function(imualign_unity target)
  if(IMUALIGN_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${IMUALIGN_UNITY_BATCH_SIZE})
  endif()
endfunction()

# imualign_stage(name DEPS dep...): a library of one pipeline stage, alias imualign::name.
# Sources are the .cpp files of lib/imualign/<name>/ and its sub-folders (io/ has study/, tables/, sweep/, yaml/).
function(imualign_stage name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(sources)
    add_library(imualign_${name} ${sources})
    set_target_properties(imualign_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    set(scope PUBLIC)
    imualign_set_warnings(imualign_${name})
    imualign_unity(imualign_${name})
  else()
    add_library(imualign_${name} INTERFACE)  # a header-only stage
    set(scope INTERFACE)
  endif()
  add_library(imualign::${name} ALIAS imualign_${name})
  set_target_properties(imualign_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(imualign_${name} ${scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib> $<INSTALL_INTERFACE:include>)
  target_link_libraries(imualign_${name} ${scope} ${ARG_DEPS})
  set_property(GLOBAL APPEND PROPERTY IMUALIGN_STAGES imualign_${name})
endfunction()

# imualign_tests(stage LIBS lib...): one gtest executable per tests/<stage>/*_test.cpp,
# registered with CTest as <stage>/<name>.
function(imualign_tests stage)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*_test.cpp)
  foreach(source ${test_sources})
    get_filename_component(base ${source} NAME_WE)
    string(REGEX REPLACE "_test$" "" short ${base})
    set(target test_${stage}_${short})
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE ${ARG_LIBS} imualign_test_support GTest::gtest GTest::gtest_main)
    imualign_set_warnings(${target})
    add_test(NAME ${stage}/${short} COMMAND ${target})
    set_tests_properties(${stage}/${short} PROPERTIES
      ENVIRONMENT "IMUALIGN_SOURCE_DIR=${PROJECT_SOURCE_DIR};IMUALIGN_BINARY=$<TARGET_FILE:imualign>")
  endforeach()
endfunction()

# imualign_embed_text(target SYMBOL ns::name INPUT file): compiles the bytes of `file` into `target` as
# `std::string_view ns::name()`, regenerated whenever the file changes.
function(imualign_embed_text target)
  cmake_parse_arguments(ARG "" "SYMBOL;INPUT" "" ${ARGN})
  string(REGEX MATCH "^(.*)::([^:]+)$" _ "${ARG_SYMBOL}")
  set(ns "${CMAKE_MATCH_1}")
  set(sym "${CMAKE_MATCH_2}")
  get_filename_component(base "${ARG_INPUT}" NAME_WE)
  set(out "${CMAKE_CURRENT_BINARY_DIR}/embedded/${base}_embedded.cpp")
  add_custom_command(
    OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -DINPUT=${ARG_INPUT} -DOUTPUT=${out} -DSYMBOL=${sym} -DNAMESPACE=${ns}
            -P ${PROJECT_SOURCE_DIR}/lib/cmake/EmbedText.cmake
    DEPENDS "${ARG_INPUT}" ${PROJECT_SOURCE_DIR}/lib/cmake/EmbedText.cmake
    COMMENT "Embedding ${ARG_INPUT}" VERBATIM)
  target_sources(${target} PRIVATE "${out}")
endfunction()
