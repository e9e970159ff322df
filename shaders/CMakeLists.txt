# Compute shaders: GLSL 4.50 compiled to SPIR-V by glslangValidator at build time, checked
# by spirv-val, and embedded in the binary as uint32_t arrays (glslangValidator --vn), so
# nothing is compiled from GLSL at run time. Target probedeform_shaders: an interface
# library whose include path holds shaders/<name>_spv.h and the shared deform_layout.h.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)

# Vulkan 1.1: the oldest API the backend runs on.
set(shader_target_env vulkan1.1)
set(shader_include_dir ${CMAKE_CURRENT_BINARY_DIR}/include)
file(GLOB shader_includes CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl ${CMAKE_CURRENT_SOURCE_DIR}/*.h)

set(shader_headers)
foreach(name deform_points transform_points)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp)
  set(spirv ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv)
  set(header ${shader_include_dir}/shaders/${name}_spv.h)
  add_custom_command(
    OUTPUT ${spirv} ${header}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env ${shader_target_env} -I${CMAKE_CURRENT_SOURCE_DIR}
            -o ${spirv} ${source}
    COMMAND ${SPIRV_VAL} --target-env ${shader_target_env} ${spirv}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env ${shader_target_env} -I${CMAKE_CURRENT_SOURCE_DIR}
            --vn ${name}_spv -o ${header} ${source}
    DEPENDS ${source} ${shader_includes}
    COMMENT "GLSL -> SPIR-V: ${name}.comp"
    VERBATIM)
  list(APPEND shader_headers ${header})
endforeach()

add_custom_target(probedeform_shader_spirv DEPENDS ${shader_headers})
add_library(probedeform_shaders INTERFACE)
target_include_directories(probedeform_shaders INTERFACE
  ${shader_include_dir} ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(probedeform_shaders probedeform_shader_spirv)
