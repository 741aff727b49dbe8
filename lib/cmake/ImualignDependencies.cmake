# Every dependency is a Debian package; a missing one stops configuration with the package to install.
function(imualign_require_package name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "imualign: ${name} not found. Install the Debian package '${debian_package}' "
                        "(apt-get install ${debian_package}) or run scripts/setup.")
  endif()
endfunction()

imualign_require_package(Eigen3 libeigen3-dev 3.3 NO_MODULE)
# libnlopt-cxx-dev installs its config as cmake/nlopt_cxx/NLoptConfig.cmake (target NLopt::nlopt_cxx).
find_package(NLopt CONFIG QUIET NAMES NLopt
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
if(NOT NLopt_FOUND OR NOT TARGET NLopt::nlopt_cxx)
  message(FATAL_ERROR "imualign: NLopt (C++) not found. Install the Debian package 'libnlopt-cxx-dev' "
                      "(apt-get install libnlopt-cxx-dev) or run scripts/setup.")
endif()
imualign_require_package(yaml-cpp libyaml-cpp-dev)
imualign_require_package(CLI11 libcli11-dev CONFIG)
imualign_require_package(fmt libfmt-dev)
imualign_require_package(Boost libboost-math-dev 1.71)
imualign_require_package(nlohmann_json nlohmann-json3-dev 3.2)
imualign_require_package(Threads libc6-dev)
if(IMUALIGN_BUILD_TESTS)
  imualign_require_package(GTest "libgtest-dev libgmock-dev")
endif()
if(IMUALIGN_BUILD_BENCHMARKS)
  imualign_require_package(benchmark libbenchmark-dev)
endif()
# PLplot (C API, svg device) draws the report's figures; Debian ships no CMake config for it, so pkg-config.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(PLPLOT QUIET IMPORTED_TARGET plplot)
endif()
if(NOT PLPLOT_FOUND)
  message(FATAL_ERROR "imualign: PLplot not found. Install the Debian package 'libplplot-dev' "
                      "(apt-get install libplplot-dev) or run scripts/setup.")
endif()
# libmatio reads and writes MATLAB .mat files (MAT v5; v7.3 through Debian's HDF5 build) for formats/is2b;
# Debian ships no CMake config for it either, so pkg-config.
if(PkgConfig_FOUND)
  pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
endif()
if(NOT MATIO_FOUND)
  message(FATAL_ERROR "imualign: matio not found. Install the Debian package 'libmatio-dev' "
                      "(apt-get install libmatio-dev) or run scripts/setup.")
endif()
# formats/is2b.cpp loads libmatio with dlopen on first use (it brings HDF5 and 30 more shared libraries, whose
# loading every command would otherwise pay at start-up): IMUALIGN_MATIO_SONAME is the name it opens, the SONAME of
# the library pkg-config found (libmatio.so.11 on Debian 12), so the binary needs only the runtime package.
find_library(IMUALIGN_MATIO_LIBRARY NAMES matio HINTS ${MATIO_LIBRARY_DIRS} REQUIRED)
set(IMUALIGN_MATIO_SONAME "")
if(CMAKE_OBJDUMP)
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${IMUALIGN_MATIO_LIBRARY} OUTPUT_VARIABLE matio_dump ERROR_QUIET)
  string(REGEX MATCH "SONAME +([^ \t\r\n]+)" _ "${matio_dump}")
  set(IMUALIGN_MATIO_SONAME "${CMAKE_MATCH_1}")
endif()
if(NOT IMUALIGN_MATIO_SONAME)
  get_filename_component(IMUALIGN_MATIO_SONAME "${IMUALIGN_MATIO_LIBRARY}" REALPATH)  # no objdump: the file itself
endif()
message(STATUS "imualign: libmatio is loaded at run time as ${IMUALIGN_MATIO_SONAME}")
