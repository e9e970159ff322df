cmake_minimum_required(VERSION 3.25)
project(probedeform VERSION 0.1.0 LANGUAGES CXX)

# Targets: probedeform_core (math, weights, rig, deform, io),
# probedeform_gpu (the Vulkan backend, with probedeform_shaders),
# probedeform (the CLI), probedeform_shared (libprobedeform, the installed library:
# cmake/probedeform_install.cmake), probedeform_tests, bench programs, fuzz targets (clang only).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PROBEDEFORM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PROBEDEFORM_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(PROBEDEFORM_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# The Vulkan backend, where Vulkan is found; without it --backend vulkan is one error and
# auto takes simd (src/gpu/gpu_unavailable.cpp).
option(PROBEDEFORM_WITH_VULKAN "The Vulkan backend, where Vulkan is found" ON)
if(PROBEDEFORM_WITH_VULKAN)
  find_package(Vulkan 1.1)
  if(NOT Vulkan_FOUND)
    message(WARNING "Vulkan not found: building without the Vulkan backend (PROBEDEFORM_WITH_VULKAN=OFF)")
    set(PROBEDEFORM_WITH_VULKAN OFF CACHE BOOL "The Vulkan backend" FORCE)
  endif()
endif()
# OpenVDB point caches (.vdb), where OpenVDB is found; without it a .vdb path is one error
# naming the file (src/vdb/vdb_unavailable.cpp). Debian installs OpenVDB's
# FindOpenVDB.cmake in a folder of its own.
option(PROBEDEFORM_WITH_OPENVDB "Read and write OpenVDB point caches (.vdb), where OpenVDB is found" ON)
if(PROBEDEFORM_WITH_OPENVDB)
  file(GLOB openvdb_module_dirs /usr/lib/*/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB)
  list(APPEND CMAKE_MODULE_PATH ${openvdb_module_dirs})
  find_package(OpenVDB COMPONENTS openvdb)
  if(NOT OpenVDB_FOUND)
    message(WARNING "OpenVDB not found: building without .vdb support (PROBEDEFORM_WITH_OPENVDB=OFF)")
    set(PROBEDEFORM_WITH_OPENVDB OFF CACHE BOOL "Read and write OpenVDB point caches (.vdb)" FORCE)
  endif()
endif()
# Pictures (render): libpng and stb, where found (src/CMakeLists.txt).
option(PROBEDEFORM_WITH_RENDER "Draw pictures (render), where libpng and stb are found" ON)
if((NOT PROBEDEFORM_WITH_OPENVDB OR NOT PROBEDEFORM_WITH_VULKAN) AND (PROBEDEFORM_BUILD_TESTS OR PROBEDEFORM_BUILD_BENCH))
  message(FATAL_ERROR "the tests and benchmarks need OpenVDB and Vulkan: without them, configure with "
                      "-DPROBEDEFORM_BUILD_TESTS=OFF -DPROBEDEFORM_BUILD_BENCH=OFF (scripts/minimal_build.sh)")
endif()
find_package(tinyobjloader REQUIRED)
# CHOLMOD (SuiteSparse) for the mesh deformer's factor; Debian 12's SuiteSparse ships no
# CMake package. Without it (not found, or PROBEDEFORM_WITH_CHOLMOD=OFF) the mesh deformer
# uses Eigen's SimplicialLDLT.
option(PROBEDEFORM_WITH_CHOLMOD "Factor the mesh deformer's system with CHOLMOD where it is found" ON)
if(PROBEDEFORM_WITH_CHOLMOD)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(CHOLMOD_LIBRARY cholmod)
  find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig)
endif()
if(PROBEDEFORM_WITH_CHOLMOD AND CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSE_CONFIG_LIBRARY)
  add_library(probedeform_cholmod INTERFACE)
  target_include_directories(probedeform_cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
  target_link_libraries(probedeform_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSE_CONFIG_LIBRARY})
  target_compile_definitions(probedeform_cholmod INTERFACE PROBEDEFORM_HAVE_CHOLMOD)
  message(STATUS "mesh deformer: CHOLMOD ${CHOLMOD_LIBRARY}")
else()
  message(STATUS "mesh deformer: CHOLMOD not found or PROBEDEFORM_WITH_CHOLMOD=OFF, using Eigen's SimplicialLDLT")
endif()

add_library(probedeform_warnings INTERFACE)
target_compile_options(probedeform_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual)

if(PROBEDEFORM_BUILD_FUZZ)
  # Coverage instrumentation for everything the fuzz targets link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
if(PROBEDEFORM_WITH_VULKAN)
  add_subdirectory(shaders)
endif()
add_subdirectory(src)
include(cmake/probedeform_install.cmake)
if(NOT PROBEDEFORM_WITH_RENDER AND (PROBEDEFORM_BUILD_TESTS OR PROBEDEFORM_BUILD_BENCH))
  message(FATAL_ERROR "the tests and benchmarks draw pictures: without render, configure with "
                      "-DPROBEDEFORM_BUILD_TESTS=OFF -DPROBEDEFORM_BUILD_BENCH=OFF (scripts/minimal_build.sh)")
endif()
if(PROBEDEFORM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PROBEDEFORM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PROBEDEFORM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(assets)
# The Python module (python/, docs/python.md), where Python 3's development files, NumPy and
# pybind11 are found (python3-dev, python3-numpy, pybind11-dev).
option(PROBEDEFORM_WITH_PYTHON "The Python module probedeform, where Python 3, NumPy and pybind11 are found" ON)
if(PROBEDEFORM_WITH_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "Python module: not built: needs python3-dev, python3-numpy and pybind11-dev for the Python found (-DPython3_EXECUTABLE=... picks another)")
    set(PROBEDEFORM_WITH_PYTHON OFF)
  endif()
endif()
