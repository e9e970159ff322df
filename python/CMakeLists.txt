# The Python module `probedeform` (docs/python.md): pybind11 over the facade of src/api/
# (compiled in here, so that the module needs no libprobedeform.so beside it) and the static
# folders below it, for what the facade does not offer (a NumPy array deformed in place of a
# file). Built into build/python/, where PYTHONPATH finds it.
file(GLOB python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB python_api_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/api/*.cpp)
# compare is the command's own (its JSON summary); the CLI's static library is not -fPIC.
pybind11_add_module(probedeform_python NO_EXTRAS ${python_sources} ${python_api_sources}
  ${PROJECT_SOURCE_DIR}/src/cli/compare_command.cpp)
set_target_properties(probedeform_python PROPERTIES
  OUTPUT_NAME probedeform
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(probedeform_python PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(probedeform_python PRIVATE PROBEDEFORM_VERSION="${PROJECT_VERSION}")
target_link_libraries(probedeform_python PRIVATE probedeform_pipeline probedeform_mesh nlohmann_json::nlohmann_json
  Python3::NumPy)
# Only PyInit_probedeform is exported: the static folders stay hidden, as in libprobedeform.
target_link_options(probedeform_python PRIVATE -Wl,--exclude-libs,ALL)
# The interpreter the module was built for (its ABI), for the docs' and tests' commands.
file(CREATE_LINK ${Python3_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/python3 SYMBOLIC)

# Into the prefix's site-packages: Debian's python3 reads lib/python3/dist-packages of
# /usr (and /usr/local), other Pythons lib/pythonX.Y/site-packages.
if(Python3_SITEARCH MATCHES "dist-packages$")
  set(python_install_default lib/python3/dist-packages)
else()
  string(REGEX REPLACE "^.*/(lib[^/]*/python[^/]+/site-packages)$" "\\1" python_install_default "${Python3_SITEARCH}")
endif()
set(PROBEDEFORM_PYTHON_INSTALL_DIR ${python_install_default} CACHE STRING
  "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS probedeform_python LIBRARY DESTINATION ${PROBEDEFORM_PYTHON_INSTALL_DIR})

if(PROBEDEFORM_BUILD_TESTS)
  # pytest on the module just built; skipped (77) where pytest is missing.
  add_test(NAME python_module
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PROBEDEFORM_BUILD=${PROJECT_BINARY_DIR}
            sh -c "${Python3_EXECUTABLE} -c 'import pytest' 2>/dev/null || { echo 'python_module: pytest not installed (python3-pytest)'; exit 77; }; exec ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_module PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
