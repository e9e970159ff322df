# The browser probe editor (`probedeform edit`, src/cli/edit/): an HTTP server on loopback
# (cpp-httplib: Debian's libcpp-httplib-dev, found by pkg-config) and its page (web/), with three.js
# from npm (web/package-lock.json) copied into the build and embedded in the binary, so that
# nothing is fetched at run time. ON where httplib is found and web/node_modules is there or
# `npm ci` makes it; otherwise OFF, and `edit` is one error (src/cli/edit/unavailable.cpp).
# Sets probedeform_editor_sources, the CLI's sources of the editor, and
# probedeform_editor_libraries, what they link.
option(PROBEDEFORM_WITH_EDITOR "The browser probe editor (edit), where cpp-httplib and the page's npm packages are found" ON)
set(editor_web ${PROJECT_SOURCE_DIR}/web)
set(editor_three ${editor_web}/node_modules/three)
if(PROBEDEFORM_WITH_EDITOR)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(CPP_HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
  endif()
  if(CPP_HTTPLIB_FOUND AND NOT EXISTS ${editor_three}/build/three.module.js)
    find_program(NPM_EXECUTABLE npm)
    if(NPM_EXECUTABLE)
      message(STATUS "editor: npm ci in web/")
      execute_process(COMMAND ${NPM_EXECUTABLE} ci --no-audit --no-fund --loglevel=error
        WORKING_DIRECTORY ${editor_web} TIMEOUT 300 RESULT_VARIABLE npm_status OUTPUT_QUIET ERROR_QUIET)
    endif()
  endif()
  if(NOT CPP_HTTPLIB_FOUND)
    message(WARNING "cpp-httplib not found (libcpp-httplib-dev): building without the editor (PROBEDEFORM_WITH_EDITOR=OFF)")
    set(PROBEDEFORM_WITH_EDITOR OFF CACHE BOOL "The browser probe editor (edit)" FORCE)
  elseif(NOT EXISTS ${editor_three}/build/three.module.js)
    message(WARNING "web/node_modules has no three.js and `npm ci` in web/ did not make it: building without the editor (PROBEDEFORM_WITH_EDITOR=OFF)")
    set(PROBEDEFORM_WITH_EDITOR OFF CACHE BOOL "The browser probe editor (edit)" FORCE)
  endif()
endif()

if(NOT PROBEDEFORM_WITH_EDITOR)
  set(probedeform_editor_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/edit/unavailable.cpp)
  set(probedeform_editor_libraries)
  return()
endif()
file(GLOB probedeform_editor_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/edit/*.cpp)
list(REMOVE_ITEM probedeform_editor_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/edit/unavailable.cpp)
# The editor deforms through the library's facade (include/probedeform/), linked into the
# command statically so that the executable needs no libprobedeform.so beside it.
file(GLOB editor_api_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)
add_library(probedeform_editor_api STATIC ${editor_api_sources})
target_include_directories(probedeform_editor_api PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(probedeform_editor_api PRIVATE PROBEDEFORM_VERSION="${PROJECT_VERSION}")
target_link_libraries(probedeform_editor_api PRIVATE probedeform_pipeline probedeform_warnings)
set(probedeform_editor_libraries PkgConfig::CPP_HTTPLIB probedeform_editor_api)

# The page's files, copied into build/web/ at build time (the served name, then the source)
# and embedded by the generated editor_assets.cpp (.incbin of each copy).
set(editor_files
  "index.html|${editor_web}/index.html"
  "editor.js|${editor_web}/editor.js"
  "editor.css|${editor_web}/editor.css"
  "three.module.js|${editor_three}/build/three.module.js"
  "TransformControls.js|${editor_three}/examples/jsm/controls/TransformControls.js"
  "OrbitControls.js|${editor_three}/examples/jsm/controls/OrbitControls.js"
  "LICENSE-three.txt|${editor_three}/LICENSE")
set(editor_copies)
set(editor_table "")
set(editor_blobs "")
set(index 0)
foreach(entry IN LISTS editor_files)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 served)
  list(GET parts 1 source)
  set(copy ${CMAKE_CURRENT_BINARY_DIR}/web/${served})
  add_custom_command(OUTPUT ${copy} COMMAND ${CMAKE_COMMAND} -E copy ${source} ${copy} DEPENDS ${source}
    COMMENT "editor: web/${served}")
  list(APPEND editor_copies ${copy})
  string(APPEND editor_blobs
    "    \".balign 16\\n\"\n    \"editor_asset_${index}_begin:\\n\"\n    \".incbin \\\"${copy}\\\"\\n\"\n"
    "    \"editor_asset_${index}_end:\\n\"\n")
  string(APPEND editor_table "    {\"${served}\", editor_asset_${index}_begin, editor_asset_${index}_end},\n")
  string(APPEND editor_declarations "extern \"C\" const char editor_asset_${index}_begin[], editor_asset_${index}_end[];\n")
  math(EXPR index "${index} + 1")
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/cli/edit/editor_assets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/editor_assets.cpp @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/editor_assets.cpp PROPERTIES OBJECT_DEPENDS "${editor_copies}")
add_custom_target(probedeform_editor_web DEPENDS ${editor_copies})
list(APPEND probedeform_editor_sources ${CMAKE_CURRENT_BINARY_DIR}/editor_assets.cpp)
