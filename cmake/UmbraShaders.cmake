# umbra_add_shader(TARGET NAME): compiles kernels/vulkan/shaders/NAME.comp with glslc into
# SPIR-V embedded in TARGET, and generates its accessor
#   #include "NAME_spirv.hpp"   ->   std::span<const std::uint32_t> umbra::kernels::gpu::NAME_spirv()
# glslc sees the same headers as the C++ (kernels/*_common.h, kernels/glsl_prelude.h) with
# UMBRA_GLSL defined. A new kernel's shader is one line in kernels/CMakeLists.txt.
# SOURCE path.comp takes the shader from elsewhere (a test's own shader).
function(umbra_add_shader target name)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "SOURCE" "")
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/shaders)
  file(MAKE_DIRECTORY ${dir})
  set(source ${PROJECT_SOURCE_DIR}/kernels/vulkan/shaders/${name}.comp)
  if(arg_SOURCE)
    set(source ${arg_SOURCE})
  endif()
  set(words ${dir}/${name}.spv.inc)
  add_custom_command(
    OUTPUT ${words}
    COMMAND ${GLSLC} -DUMBRA_GLSL -I${PROJECT_SOURCE_DIR} --target-env=vulkan1.1 -O -Werror
            -mfmt=c -MD -MF ${words}.d -o ${words} ${source}
    DEPENDS ${source}
    DEPFILE ${words}.d
    COMMENT "glslc ${name}.comp"
    VERBATIM)
  set(UMBRA_SHADER_NAME ${name})
  configure_file(${PROJECT_SOURCE_DIR}/cmake/shader_spirv.hpp.in ${dir}/${name}_spirv.hpp @ONLY)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/shader_spirv.cpp.in ${dir}/${name}_spirv.cpp @ONLY)
  target_sources(${target} PRIVATE ${words} ${dir}/${name}_spirv.cpp)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${dir}>)
endfunction()
