find_package(GTest REQUIRED)
include(GoogleTest)

# Tests mirror src/ file for file: tests/math/so3_test.cpp tests src/math/so3.cpp.
# One executable per src/ folder, linking that folder's library.
function(probedeform_tests folder library)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  set(target probedeform_${folder}_tests)
  add_executable(${target} ${sources})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/*.hpp
  target_link_libraries(${target} PRIVATE ${library} nlohmann_json::nlohmann_json
    GTest::gtest GTest::gtest_main probedeform_warnings)
  # Where the CLI tests find the executable, the bundled assets and a scratch folder.
  target_compile_definitions(${target} PRIVATE
    PROBEDEFORM_EXE="$<TARGET_FILE:probedeform>"
    PROBEDEFORM_MAKE_ASSETS="$<TARGET_FILE:make_assets>"
    PROBEDEFORM_ASSETS="${PROJECT_SOURCE_DIR}/assets"
    PROBEDEFORM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp/${folder}")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
endfunction()

probedeform_tests(util probedeform_util)
probedeform_tests(math probedeform_math)
probedeform_tests(weights probedeform_weights)
probedeform_tests(rig probedeform_rig)
probedeform_tests(deform probedeform_deform)
probedeform_tests(mesh probedeform_mesh)
probedeform_tests(simd probedeform_simd)
probedeform_tests(render probedeform_render)
probedeform_tests(io probedeform_io)
# .vdb files written and read with OpenVDB itself, for the vdb and cli tests. One
# translation unit behind a plain C++ header, so the tests do not compile OpenVDB's headers.
add_library(probedeform_vdb_fixture STATIC vdb/vdb_fixture.cpp)
target_include_directories(probedeform_vdb_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probedeform_vdb_fixture PRIVATE OpenVDB::openvdb TBB::tbb probedeform_warnings)
probedeform_tests(vdb "probedeform_vdb;probedeform_vdb_fixture")
probedeform_tests(gpu "probedeform_gpu;probedeform_io")
probedeform_tests(cli "probedeform_cli;probedeform_vdb_fixture")
if(TARGET probedeform_cli_tests)
  add_dependencies(probedeform_cli_tests probedeform make_assets)
endif()
