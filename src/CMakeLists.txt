# The folder list is the architecture:
#   util -> math -> weights -> rig -> deform -> io -> cli
# No folder includes from one later in the list.
file(GLOB PROBEDEFORM_CORE_SOURCES CONFIGURE_DEPENDS
  util/*.cpp math/*.cpp weights/*.cpp rig/*.cpp deform/*.cpp io/*.cpp)
add_library(probedeform_core STATIC ${PROBEDEFORM_CORE_SOURCES})
target_include_directories(probedeform_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probedeform_core
  PUBLIC Eigen3::Eigen TBB::tbb Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json probedeform_warnings)

file(GLOB PROBEDEFORM_CLI_SOURCES CONFIGURE_DEPENDS cli/*.cpp)
add_executable(probedeform ${PROBEDEFORM_CLI_SOURCES})
target_link_libraries(probedeform PRIVATE probedeform_core CLI11::CLI11
  nlohmann_json::nlohmann_json probedeform_warnings)
