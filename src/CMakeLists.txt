# The folder list is the architecture:
#   util -> math -> weights -> rig -> deform -> mesh -> simd -> render -> io -> vdb -> gpu -> pipeline -> api -> cli
# No folder includes from one later in the list. Each folder is a static library that
# links the ones before it; probedeform_core is all of them. api/ is the installed shared
# library (include/probedeform/), so the static ones are position-independent; without
# semantic interposition, which nothing needs, -fPIC costs no inlining.
# EXCLUDE names files of the folder (relative to src/) that this build leaves out.
function(probedeform_library name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;PRIVATE_DEPENDS;EXCLUDE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  foreach(excluded IN LISTS ARG_EXCLUDE)
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${excluded})
  endforeach()
  add_library(probedeform_${name} STATIC ${sources})
  set_target_properties(probedeform_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(probedeform_${name} PRIVATE -fno-semantic-interposition)
  target_include_directories(probedeform_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(probedeform_${name} PUBLIC ${ARG_DEPENDS}
    PRIVATE ${ARG_PRIVATE_DEPENDS} probedeform_warnings)
endfunction()

probedeform_library(util DEPENDS Threads::Threads TBB::tbb)
target_include_directories(probedeform_util PUBLIC ${PROJECT_SOURCE_DIR}/include)  # probedeform/error.hpp
# The float splat kernel (math/splat_block_float_kernel.inc, the simd backend's splat rules),
# compiled once per instruction set like the simd kernel below: fused where the target has
# FMA (it agrees with the double rules to rounding, not bit for bit). Off x86, only the
# baseline's.
set(splat_float_flags -O3 -fno-math-errno -ffp-contract=fast -Wno-psabi)
set_source_files_properties(math/splat_block_float_baseline.cpp PROPERTIES COMPILE_OPTIONS "${splat_float_flags}")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  probedeform_library(math DEPENDS probedeform_util Eigen3::Eigen)
  set_property(SOURCE math/splat_block_float.cpp APPEND PROPERTY COMPILE_DEFINITIONS PROBEDEFORM_SPLAT_X86=1)
  set_source_files_properties(math/splat_block_float_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "${splat_float_flags};-mavx2;-mfma")
  set_source_files_properties(math/splat_block_float_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "${splat_float_flags};-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw")
else()
  probedeform_library(math DEPENDS probedeform_util Eigen3::Eigen
    EXCLUDE math/splat_block_float_avx2.cpp math/splat_block_float_avx512.cpp)
endif()
# The splat rules on a block of lanes (math/splat_block.cpp: AVX-512, AVX2 and baseline entry
# points, chosen at run time): never contracted into fused multiply-adds, so that every
# instruction set rounds as the scalar rules do; sqrt vectorises without errno; its generic
# vectors never cross a call (all inlined).
set_source_files_properties(math/splat_block.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi")
probedeform_library(weights DEPENDS probedeform_math)
probedeform_library(rig DEPENDS probedeform_weights PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
probedeform_library(deform DEPENDS probedeform_rig TBB::tbb)
# The mesh deformer: the as-rigid-as-possible solve, harmonic weights, stiffness.
probedeform_library(mesh DEPENDS probedeform_deform
  PRIVATE_DEPENDS $<TARGET_NAME_IF_EXISTS:probedeform_cholmod> TBB::tbb)
# The native float backend (--backend simd): the lie blend's float kernel, simd_kernel.inc,
# compiled once per instruction set (each file its own flags and namespace) and chosen at
# run time, so the same binary runs on any x86-64. -fno-math-errno lets sqrt vectorise;
# -ffp-contract=fast fuses a*b + c where the target has FMA; -Wno-psabi silences GCC's note
# on 64-byte vectors, which never cross a function boundary there (all inlined).
# Elsewhere (aarch64, ...) neither the -m flags nor __builtin_cpu_supports' x86 features
# exist: only the baseline kernel is built (4-lane generic vectors), and simd_deformer.cpp,
# without PROBEDEFORM_SIMD_X86, dispatches nothing.
set(simd_kernel_flags -O3 -fno-math-errno -ffp-contract=fast -Wno-psabi)
set_source_files_properties(simd/simd_kernel_baseline.cpp PROPERTIES
  COMPILE_OPTIONS "${simd_kernel_flags}")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  probedeform_library(simd DEPENDS probedeform_deform TBB::tbb)
  set_property(SOURCE simd/simd_deformer.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS PROBEDEFORM_SIMD_X86=1)
  set_source_files_properties(simd/simd_kernel_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "${simd_kernel_flags};-mavx2;-mfma")
  set_source_files_properties(simd/simd_kernel_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "${simd_kernel_flags};-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw")
else()
  probedeform_library(simd DEPENDS probedeform_deform TBB::tbb
    EXCLUDE simd/simd_kernel_avx2.cpp simd/simd_kernel_avx512.cpp)
endif()
# Pictures: a software rasteriser, PNG files (libpng), text (stb_easy_font). Without them
# (PROBEDEFORM_WITH_RENDER=OFF) `render` is one error naming the picture.
if(PROBEDEFORM_WITH_RENDER)
  find_package(PNG)
  find_path(STB_INCLUDE_DIR stb_easy_font.h PATH_SUFFIXES stb)
  if(NOT PNG_FOUND OR NOT STB_INCLUDE_DIR)
    message(WARNING "libpng or stb not found: building without render (PROBEDEFORM_WITH_RENDER=OFF)")
    set(PROBEDEFORM_WITH_RENDER OFF CACHE BOOL "Draw pictures (render): libpng and stb" FORCE)
  endif()
endif()
if(PROBEDEFORM_WITH_RENDER)
  probedeform_library(render DEPENDS probedeform_math PRIVATE_DEPENDS PNG::PNG)
  target_include_directories(probedeform_render PRIVATE ${STB_INCLUDE_DIR})
endif()
probedeform_library(io DEPENDS probedeform_util PRIVATE_DEPENDS tinyobjloader::tinyobjloader_double)
# OpenVDB point caches, behind io::PointFile; OpenVDB's headers stay in its .cpp files.
# Without OpenVDB: the codecs' names, and VdbPointFile as one error naming the file.
if(PROBEDEFORM_WITH_OPENVDB)
  probedeform_library(vdb DEPENDS probedeform_io PRIVATE_DEPENDS OpenVDB::openvdb TBB::tbb
    EXCLUDE vdb/vdb_unavailable.cpp)
else()
  file(GLOB vdb_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS vdb/*.cpp)
  list(REMOVE_ITEM vdb_sources vdb/vdb_unavailable.cpp vdb/position_codec_names.cpp)
  probedeform_library(vdb DEPENDS probedeform_io EXCLUDE ${vdb_sources})
endif()
# The Vulkan backend: its host code here, its shaders in shaders/ (embedded SPIR-V).
# Without Vulkan: no device, and the reason (gpu/gpu_unavailable.cpp).
if(PROBEDEFORM_WITH_VULKAN)
  probedeform_library(gpu DEPENDS probedeform_deform Vulkan::Vulkan
    PRIVATE_DEPENDS probedeform_shaders TBB::tbb EXCLUDE gpu/gpu_unavailable.cpp)
else()
  file(GLOB gpu_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS gpu/*.cpp)
  list(REMOVE_ITEM gpu_sources gpu/gpu_unavailable.cpp)
  probedeform_library(gpu DEPENDS probedeform_deform EXCLUDE ${gpu_sources})
endif()

# What a run does with a file, whatever runs it: the backend chosen with its fallback, any
# point format opened by its extension, and which attributes follow the deformation as what.
probedeform_library(pipeline DEPENDS probedeform_deform probedeform_simd probedeform_vdb probedeform_gpu
  PRIVATE_DEPENDS TBB::tbb)

add_subdirectory(api)

add_library(probedeform_core INTERFACE)
target_link_libraries(probedeform_core INTERFACE probedeform_deform probedeform_mesh probedeform_io)

# The commands are a library so that tests can call them; main.cpp only parses arguments.
file(GLOB cli_sources CONFIGURE_DEPENDS cli/*.cpp cli/bench/*.cpp)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
if(PROBEDEFORM_WITH_RENDER)
  file(GLOB render_command_sources CONFIGURE_DEPENDS cli/render/*.cpp)
  list(REMOVE_ITEM render_command_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/render/unavailable.cpp)
else()
  set(render_command_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/render/unavailable.cpp)
endif()
list(APPEND cli_sources ${render_command_sources})
# The browser probe editor (edit), where cpp-httplib and three.js are found.
include(${PROJECT_SOURCE_DIR}/cmake/probedeform_editor.cmake)
list(APPEND cli_sources ${probedeform_editor_sources})
add_library(probedeform_cli STATIC ${cli_sources})
target_include_directories(probedeform_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probedeform_cli PUBLIC probedeform_core probedeform_pipeline $<TARGET_NAME_IF_EXISTS:probedeform_render>
  PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11 probedeform_warnings)
target_link_libraries(probedeform_cli PRIVATE ${probedeform_editor_libraries})
# `bench` names the build type beside its timings.
set_property(SOURCE cli/bench/machine.cpp APPEND PROPERTY COMPILE_DEFINITIONS PROBEDEFORM_BUILD_TYPE="$<CONFIG>")

add_executable(probedeform cli/main.cpp)
target_link_libraries(probedeform PRIVATE probedeform_cli CLI11::CLI11 probedeform_warnings)
