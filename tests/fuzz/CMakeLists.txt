# libFuzzer targets: configure with CC=clang CXX=clang++ -DPROBEDEFORM_BUILD_FUZZ=ON.
# Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput; run as
#   build-fuzz/tests/fuzz/fuzz_ply -max_total_time=180 tests/fuzz/corpus/ply
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PROBEDEFORM_BUILD_FUZZ needs clang (CXX=clang++)")
endif()
file(GLOB PROBEDEFORM_FUZZ_SOURCES CONFIGURE_DEPENDS fuzz_*.cpp)
foreach(source ${PROBEDEFORM_FUZZ_SOURCES})
  get_filename_component(target ${source} NAME_WE)
  add_executable(${target} ${source})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE probedeform_core nlohmann_json::nlohmann_json)
endforeach()
# VDB input is read by src/vdb, which probedeform_core does not include.
target_link_libraries(fuzz_vdb PRIVATE probedeform_vdb)
