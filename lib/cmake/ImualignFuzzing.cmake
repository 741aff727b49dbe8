# IMUALIGN_BUILD_FUZZERS: libFuzzer harnesses (tests/fuzz/fuzz_*.cpp). They need clang and its libFuzzer
# runtime (Debian 12: clang, libclang-rt-14-dev); with them, every target of this build is instrumented for
# coverage and compiled with ASan+UBSan, so this is a build of its own (scripts/fuzz uses build-fuzz/).
# Sets IMUALIGN_FUZZING_ENABLED; must be included before the libraries are added.
set(IMUALIGN_FUZZING_ENABLED OFF)
if(NOT IMUALIGN_BUILD_FUZZERS)
  return()
endif()

set(IMUALIGN_FUZZ_SANITIZERS "address,undefined")
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(WARNING "imualign: IMUALIGN_BUILD_FUZZERS is ON but the compiler is ${CMAKE_CXX_COMPILER_ID}, not Clang: "
                 "no fuzz harnesses are built. Configure with -DCMAKE_CXX_COMPILER=clang++ (or run scripts/fuzz).")
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,${IMUALIGN_FUZZ_SANITIZERS}")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,${IMUALIGN_FUZZ_SANITIZERS}")
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]] IMUALIGN_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT IMUALIGN_HAVE_LIBFUZZER)
  message(WARNING "imualign: IMUALIGN_BUILD_FUZZERS is ON but '-fsanitize=fuzzer' does not link with "
                 "${CMAKE_CXX_COMPILER}: no fuzz harnesses are built. Install the libFuzzer runtime "
                 "(Debian 12: apt-get install libclang-rt-14-dev) or run scripts/fuzz.")
  return()
endif()

set(IMUALIGN_FUZZING_ENABLED ON)
message(STATUS "imualign: building the fuzz harnesses of tests/fuzz (libFuzzer, ${IMUALIGN_FUZZ_SANITIZERS})")
# Coverage instrumentation and sanitizers for everything the harnesses call; a UB report is a crash.
add_compile_options(-fsanitize=fuzzer-no-link,${IMUALIGN_FUZZ_SANITIZERS} -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
add_link_options(-fsanitize=${IMUALIGN_FUZZ_SANITIZERS})
