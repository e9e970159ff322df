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
probedeform_tests(io probedeform_io)
probedeform_tests(gpu "probedeform_gpu;probedeform_io")
probedeform_tests(cli probedeform_cli)
if(TARGET probedeform_cli_tests)
  add_dependencies(probedeform_cli_tests probedeform make_assets)
endif()
