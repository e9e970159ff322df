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
# The library's facade, through its installed header only (include/probedeform/).
probedeform_tests(api probedeform_shared)
add_dependencies(probedeform_api_tests probedeform)  # the bytes it compares with the command line's

# cmake --install of this build into a scratch prefix, and a program outside the build
# (install/consumer/) that finds it with find_package and with pkg-config, and deforms a cloud.
add_test(NAME install_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300)

if(TARGET probedeform_cli_tests)
  add_dependencies(probedeform_cli_tests probedeform make_assets)
endif()

# Every ```sh block of README.md and docs/*.md, run from the source root against this build
# (the rule for which blocks run is at the top of the script), so the examples stay true.
add_test(NAME docs_commands
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_doc_commands.sh ${PROJECT_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_commands PROPERTIES TIMEOUT 300)

# Every C++ source as .clang-format writes it (bash scripts/check_format.sh --fix rewrites them).
add_test(NAME code_format
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# scripts/gpu_bundle.sh into a scratch folder, and its run.sh --smoke under env -i on
# lavapipe with only the bundle's libraries (skipped where lavapipe is not installed).
if(PROBEDEFORM_BUILD_BENCH)
  add_test(NAME gpu_bundle
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/bundle_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(gpu_bundle PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77)
endif()

# The farm on a real Slurm: a one-node cluster started on this machine (as root; the test
# installs slurm-wlm and munge where they are missing), stopped by its PIDs at the end.
# Skipped (77) where it cannot start, saying why.
add_test(NAME slurm_farm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/run_slurm_tests.sh ${PROJECT_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_farm PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# The browser probe editor, where it is built: the server's checks (tests/edit/), and the page
# in headless chromium (web/test/editor_test.mjs; skipped, 77, without chromium or puppeteer).
if(PROBEDEFORM_WITH_EDITOR)
  probedeform_tests(edit "probedeform_cli;PkgConfig::CPP_HTTPLIB")
  add_dependencies(probedeform_edit_tests probedeform)
  find_program(NODE_EXECUTABLE node)
  if(NODE_EXECUTABLE)
    add_test(NAME editor_browser
      COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/web/test/editor_test.mjs $<TARGET_FILE:probedeform>
        ${PROJECT_SOURCE_DIR}/assets ${CMAKE_CURRENT_BINARY_DIR}/tmp/editor_browser
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
    set_tests_properties(editor_browser PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
  endif()
else()
  add_test(NAME editor_browser COMMAND sh -c
    "echo 'SKIPPED: this build has no editor (PROBEDEFORM_WITH_EDITOR=OFF: no cpp-httplib, or no three.js in web/node_modules)'; exit 77")
  set_tests_properties(editor_browser PROPERTIES SKIP_RETURN_CODE 77)
endif()
