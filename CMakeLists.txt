cmake_minimum_required(VERSION 3.25)
project(granserve VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Simulation and analysis server for vibrated granular mixtures")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRAN_WERROR "Treat compiler warnings as errors" OFF)
option(GRAN_BUILD_TESTS "Build the tests and benchmarks" ON)
option(GRAN_CLANG_TIDY "Run clang-tidy (.clang-tidy) on every source the build compiles; warnings fail" OFF)
option(GRAN_VALIDATE "Check the engine's invariants inside the event loop (Box2D's B2_VALIDATE): check_invariants() every GRAN_VALIDATE_EVERY events, abort with the list on a violation" OFF)
set(GRAN_VALIDATE_EVERY 1000 CACHE STRING "Events between two invariant checks of a GRAN_VALIDATE build")
option(GRAN_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; with GRAN_SANITIZE)" OFF)
if(GRAN_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GRAN_FUZZ needs clang (libFuzzer): configure with CXX=clang++; "
                      "scripts/fuzz does (Debian packages clang, libclang-rt-14-dev)")
endif()

# --- Dependencies: system packages only -------------------------------------
# Each missing dependency stops configure with the Debian package to install.
function(gran_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "${what} not found: install the Debian package ${package} "
                        "(sudo apt-get install ${package}), or run scripts/start.")
  endif()
endfunction()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 QUIET NO_MODULE)
gran_require(Eigen3_FOUND "Eigen3" libeigen3-dev)
find_package(SUNDIALS 6 QUIET)
gran_require(SUNDIALS_FOUND "SUNDIALS (CVODE)" libsundials-dev)
find_package(nlohmann_json 3.10 QUIET)
gran_require(nlohmann_json_FOUND "nlohmann-json" nlohmann-json3-dev)
find_package(PNG QUIET)
gran_require(PNG_FOUND "libpng" libpng-dev)
find_package(JPEG QUIET)
gran_require(JPEG_FOUND "libjpeg (libjpeg-turbo)" libjpeg62-turbo-dev)
# Google Highway: the engine's pair tests in SIMD, chosen at run time.
find_package(hwy QUIET)
gran_require(hwy_FOUND "Google Highway" libhwy-dev)
find_package(PkgConfig QUIET)
gran_require(PKG_CONFIG_FOUND "pkg-config" pkg-config)
pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
gran_require(HTTPLIB_FOUND "cpp-httplib" libcpp-httplib-dev)
pkg_check_modules(FFTW3 QUIET IMPORTED_TARGET fftw3)
gran_require(FFTW3_FOUND "FFTW3" libfftw3-dev)
# The planner of FFTW is made thread-safe (spectra are computed on several
# threads at once): libfftw3_threads, in the same Debian package.
find_library(GRAN_FFTW3_THREADS fftw3_threads)
gran_require(GRAN_FFTW3_THREADS "FFTW3 threads" libfftw3-dev)
pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
gran_require(OSMESA_FOUND "OSMesa" libosmesa6-dev)
pkg_check_modules(FREETYPE QUIET IMPORTED_TARGET freetype2)
gran_require(FREETYPE_FOUND "FreeType" libfreetype-dev)
pkg_check_modules(FONTCONFIG QUIET IMPORTED_TARGET fontconfig)
gran_require(FONTCONFIG_FOUND "fontconfig" libfontconfig-dev)
# Optional: the encoder of GET /api/sessions/{id}/movie (Debian's libavcodec
# and its siblings). Without it everything builds and that route answers 501
# naming the package; GRAN_MOVIE=OFF builds without it even when installed.
option(GRAN_MOVIE "Encode movies with libavcodec when pkg-config finds it" ON)
set(GRAN_HAVE_LIBAV OFF)
if(GRAN_MOVIE)
  pkg_check_modules(LIBAV QUIET IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
  if(LIBAV_FOUND)
    set(GRAN_HAVE_LIBAV ON)
  else()
    message(STATUS "libavcodec not found: movies answer 501 (install libavcodec-dev "
                   "libavformat-dev libswscale-dev libavutil-dev for them)")
  endif()
endif()
# Optional: MPI for gransim sweep on a cluster (Debian's OpenMPI,
# libopenmpi-dev and openmpi-bin). Without it gransim sweep runs on local
# threads; GRAN_MPI=OFF builds without it even when installed.
option(GRAN_MPI "Build gransim sweep with MPI when find_package(MPI) finds it" ON)
set(GRAN_HAVE_MPI OFF)
if(GRAN_MPI)
  # The C API used from C++ (MPI::MPI_CXX without the old C++ bindings).
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI QUIET COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(GRAN_HAVE_MPI ON)
  else()
    message(STATUS "MPI not found: gransim sweep runs on local threads only (install "
                   "libopenmpi-dev openmpi-bin for mpirun)")
  endif()
endif()
if(GRAN_BUILD_TESTS)
  find_package(GTest QUIET)
  gran_require(GTest_FOUND "GoogleTest" libgtest-dev)
  find_package(benchmark QUIET)
  gran_require(benchmark_FOUND "Google Benchmark" libbenchmark-dev)
endif()

# --- Flags for our own targets (never global) --------------------------------
add_library(gran_warnings INTERFACE)
target_compile_options(gran_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${GRAN_WERROR}>:-Werror>)

# Sanitizer flags propagate (PUBLIC) so that every executable links the runtime.
add_library(gran_sanitize INTERFACE)
if(GRAN_SANITIZE)
  target_compile_options(gran_sanitize INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
    # GCC 12 reports false maybe-uninitialized warnings inside libstdc++
    # (std::regex) once ASan instruments it; keep GRAN_WERROR usable here.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
    # libFuzzer's coverage instrumentation for everything a target links.
    $<$<BOOL:${GRAN_FUZZ}>:-fsanitize=fuzzer-no-link>)
  target_link_options(gran_sanitize INTERFACE -fsanitize=address,undefined)
endif()

if(GRAN_CLANG_TIDY)
  find_program(GRAN_CLANG_TIDY_EXE NAMES clang-tidy clang-tidy-14)
  gran_require(GRAN_CLANG_TIDY_EXE "clang-tidy" clang-tidy)
endif()
include(cmake/layers.cmake)
set(GRAN_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

# clang-tidy checks the sources of core/ and server/ (not the tests).
if(GRAN_CLANG_TIDY)
  set(CMAKE_CXX_CLANG_TIDY "${GRAN_CLANG_TIDY_EXE}")
endif()
add_subdirectory(core)
add_subdirectory(server)
unset(CMAKE_CXX_CLANG_TIDY)
if(GRAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
