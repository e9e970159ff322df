# libprobedeform.so, the library a program links (include/probedeform/probedeform.hpp): the
# facade here over the static folders, linked in whole and hidden (--exclude-libs), so that
# only include/probedeform/'s names are exported and a program needs no OpenVDB, Vulkan or
# TBB headers of its own.
file(GLOB api_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(probedeform_shared SHARED ${api_sources})
add_library(probedeform::probedeform ALIAS probedeform_shared)
set_target_properties(probedeform_shared PROPERTIES
  OUTPUT_NAME probedeform
  EXPORT_NAME probedeform
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(probedeform_shared
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_features(probedeform_shared PUBLIC cxx_std_17)
target_compile_definitions(probedeform_shared PRIVATE PROBEDEFORM_VERSION="${PROJECT_VERSION}")
target_link_libraries(probedeform_shared PRIVATE probedeform_pipeline probedeform_warnings)
target_link_options(probedeform_shared PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
