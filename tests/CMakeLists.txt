find_package(GTest REQUIRED)
include(GoogleTest)

# Tests mirror src/ file for file: tests/math/so3_test.cpp tests src/math/so3.cpp.
file(GLOB_RECURSE PROBEDEFORM_TEST_SOURCES CONFIGURE_DEPENDS
  math/*_test.cpp weights/*_test.cpp rig/*_test.cpp deform/*_test.cpp io/*_test.cpp
  cli/*_test.cpp util/*_test.cpp)
add_executable(probedeform_tests ${PROBEDEFORM_TEST_SOURCES})
target_include_directories(probedeform_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probedeform_tests PRIVATE probedeform_core nlohmann_json::nlohmann_json
  GTest::gtest GTest::gtest_main probedeform_warnings)
# Where the CLI tests find the executable, the bundled assets and a scratch folder.
target_compile_definitions(probedeform_tests PRIVATE
  PROBEDEFORM_EXE="$<TARGET_FILE:probedeform>"
  PROBEDEFORM_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  PROBEDEFORM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(probedeform_tests probedeform)
gtest_discover_tests(probedeform_tests DISCOVERY_TIMEOUT 60)

if(PROBEDEFORM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
