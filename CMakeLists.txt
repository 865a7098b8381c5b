cmake_minimum_required(VERSION 3.25)
project(settle3d VERSION 0.1.0 LANGUAGES CXX)

# Release unless told otherwise: packs of tens of thousands of grains are the normal case.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SETTLE3D_BUILD_TESTS "Build the test suite" ON)
option(SETTLE3D_BUILD_BENCH "Build the benchmarks" ON)

# Determinism: no fused multiply-add contraction, no fast-math. The same scene and seed must give
# the same bytes with any thread count (and, within one binary, with scalar and batched kernels).
# -fno-math-errno and -fno-trapping-math change no result (IEEE rounding stays as written); they
# only let the compiler vectorise the branch-free batched kernels (sqrt without errno, selects
# over comparisons).
set(SETTLE3D_WARNINGS -Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND SETTLE3D_WARNINGS -Wshadow=local)
else()
  # Clang (the sanitizer and fuzz build, CMakePresets.json): its nearest to GCC's local shadowing;
  # `bool | bool` is written on purpose in the branch-free filters (no short circuit).
  list(APPEND SETTLE3D_WARNINGS -Wshadow-uncaptured-local -Wno-bitwise-instead-of-logical)
endif()
set(SETTLE3D_FP_FLAGS -ffp-contract=off -fno-fast-math -fno-math-errno -fno-trapping-math)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
# Convex hulls of grains (shape descriptors; Debian libqhull-dev, the reentrant libqhull_r).
find_package(Qhull REQUIRED)
find_package(Threads REQUIRED)

# TetGen (Debian libtet1.5-dev) ships a header and a library but no CMake config.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY NAMES tet REQUIRED)
add_library(tetgen::tetgen UNKNOWN IMPORTED)
set_target_properties(tetgen::tetgen PROPERTIES
  IMPORTED_LOCATION "${TETGEN_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${TETGEN_INCLUDE_DIR}"
  INTERFACE_COMPILE_DEFINITIONS TETLIBRARY)

# `import settle3d` (python/, docs/python.md), on when Debian's pybind11 and Python headers are
# there. Debian's python3 is preferred over others on the PATH: its python3-numpy and
# python3-pytest are the ones the tests use.
option(SETTLE3D_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev)" ON)
if(SETTLE3D_BUILD_PYTHON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    # The engine's static libraries go into the module too.
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    # Relative to the install prefix: /usr/local/lib/python3.X/dist-packages is on Debian's sys.path.
    set(SETTLE3D_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
        CACHE PATH "where `cmake --install` puts the module, relative to CMAKE_INSTALL_PREFIX")
  else()
    message(STATUS "settle3d: Python module off (pybind11-dev or python3-dev not found)")
    set(SETTLE3D_BUILD_PYTHON OFF)
  endif()
endif()

# The distributed path (settle3d-mpi, docs/petrophysics.md "Larger images"): MPI and hypre
# (Debian's libhypre-dev, which brings Open MPI), built when both are found.
find_package(MPI COMPONENTS CXX QUIET)
find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre)
find_library(HYPRE_LIBRARY NAMES HYPRE)
if(MPI_CXX_FOUND AND HYPRE_INCLUDE_DIR AND HYPRE_LIBRARY)
  set(SETTLE3D_DISTRIBUTED ON)
  message(STATUS "settle3d: distributed solves (settle3d-mpi) with hypre ${HYPRE_LIBRARY}")
else()
  set(SETTLE3D_DISTRIBUTED OFF)
  message(STATUS "settle3d: no settle3d-mpi (needs MPI and hypre: Debian's libhypre-dev)")
endif()

# libFuzzer targets for the readers (tests/fuzz), with Clang only: the `sanitize` preset
# (CMakePresets.json) turns this on with AddressSanitizer and UndefinedBehaviorSanitizer.
option(SETTLE3D_FUZZ "Build the libFuzzer targets (Clang)" OFF)
if(SETTLE3D_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SETTLE3D_FUZZ needs Clang (cmake --preset sanitize)")
  endif()
  # Coverage feedback for the fuzzer in everything it calls.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(tools)
if(SETTLE3D_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SETTLE3D_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SETTLE3D_BUILD_BENCH)
  add_subdirectory(bench)
endif()
