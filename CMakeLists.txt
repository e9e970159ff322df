cmake_minimum_required(VERSION 3.25)
project(probedeform VERSION 0.1.0 LANGUAGES CXX)

# Targets (see shared/docs/style.md): probedeform_core (math, weights, rig, deform, io),
# probedeform_gpu (the Vulkan backend, with probedeform_shaders),
# probedeform (the CLI), probedeform_tests, bench programs, fuzz targets (clang only).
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
find_package(Vulkan 1.1 REQUIRED)
# Debian installs OpenVDB's FindOpenVDB.cmake in a folder of its own.
file(GLOB openvdb_module_dirs /usr/lib/*/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB)
list(APPEND CMAKE_MODULE_PATH ${openvdb_module_dirs})
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(tinyobjloader REQUIRED)
# CHOLMOD (SuiteSparse) for the mesh deformer's factor; Debian 12's SuiteSparse ships no
# CMake package. Without it the mesh deformer uses Eigen's SimplicialLDLT.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig)
if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSE_CONFIG_LIBRARY)
  add_library(probedeform_cholmod INTERFACE)
  target_include_directories(probedeform_cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
  target_link_libraries(probedeform_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSE_CONFIG_LIBRARY})
  target_compile_definitions(probedeform_cholmod INTERFACE PROBEDEFORM_HAVE_CHOLMOD)
  message(STATUS "mesh deformer: CHOLMOD ${CHOLMOD_LIBRARY}")
else()
  message(STATUS "mesh deformer: CHOLMOD not found, using Eigen's SimplicialLDLT")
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

add_subdirectory(shaders)
add_subdirectory(src)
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
