# The folder list is the architecture:
#   util -> math -> weights -> rig -> deform -> mesh -> render -> io -> vdb -> gpu -> cli
# No folder includes from one later in the list. Each folder is a static library that
# links the ones before it; probedeform_core is all of them.
function(probedeform_library name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(probedeform_${name} STATIC ${sources})
  target_include_directories(probedeform_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(probedeform_${name} PUBLIC ${ARG_DEPENDS}
    PRIVATE ${ARG_PRIVATE_DEPENDS} probedeform_warnings)
endfunction()

probedeform_library(util DEPENDS Threads::Threads)
probedeform_library(math DEPENDS probedeform_util Eigen3::Eigen)
probedeform_library(weights DEPENDS probedeform_math)
probedeform_library(rig DEPENDS probedeform_weights PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
probedeform_library(deform DEPENDS probedeform_rig TBB::tbb)
# The mesh deformer: the as-rigid-as-possible solve, harmonic weights, stiffness.
probedeform_library(mesh DEPENDS probedeform_deform
  PRIVATE_DEPENDS $<TARGET_NAME_IF_EXISTS:probedeform_cholmod> TBB::tbb)
# Pictures: a software rasteriser, PNG files (libpng), text (stb_easy_font).
find_package(PNG REQUIRED)
find_path(STB_INCLUDE_DIR stb_easy_font.h PATH_SUFFIXES stb REQUIRED)
probedeform_library(render DEPENDS probedeform_math PRIVATE_DEPENDS PNG::PNG)
target_include_directories(probedeform_render PRIVATE ${STB_INCLUDE_DIR})
probedeform_library(io DEPENDS probedeform_util PRIVATE_DEPENDS tinyobjloader::tinyobjloader_double)
# OpenVDB point caches, behind io::PointFile; OpenVDB's headers stay in its .cpp files.
probedeform_library(vdb DEPENDS probedeform_io PRIVATE_DEPENDS OpenVDB::openvdb TBB::tbb)
# The Vulkan backend: its host code here, its shaders in shaders/ (embedded SPIR-V).
probedeform_library(gpu DEPENDS probedeform_deform Vulkan::Vulkan
  PRIVATE_DEPENDS probedeform_shaders TBB::tbb)

add_library(probedeform_core INTERFACE)
target_link_libraries(probedeform_core INTERFACE probedeform_deform probedeform_mesh probedeform_io)

# The commands are a library so that tests can call them; main.cpp only parses arguments.
file(GLOB cli_sources CONFIGURE_DEPENDS cli/*.cpp)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
add_library(probedeform_cli STATIC ${cli_sources})
target_include_directories(probedeform_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probedeform_cli PUBLIC probedeform_core probedeform_render probedeform_vdb probedeform_gpu
  PRIVATE nlohmann_json::nlohmann_json probedeform_warnings)

add_executable(probedeform cli/main.cpp)
target_link_libraries(probedeform PRIVATE probedeform_cli CLI11::CLI11 probedeform_warnings)
