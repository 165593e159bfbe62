add_library(umbra_kernels
  sem_settings.cpp
  sem_request.cpp
  sem_rays.cpp
  max_pyramid.cpp
  backend_select.cpp
  cpu/sem_march.cpp
  cpu/sem_march_group.cpp
  cpu/sem_sweep.cpp
  cpu/cpu_backend.cpp)
target_link_libraries(umbra_kernels PUBLIC umbra_core TBB::tbb PRIVATE umbra_options)

if(UMBRA_VULKAN)
  # Shaders: GLSL -> SPIR-V as a C initialiser list, #included by vulkan/shaders.cpp. glslc
  # sees the same headers as the C++ (kernels/sem_common.h) with UMBRA_GLSL defined.
  set(shader_dir ${CMAKE_CURRENT_BINARY_DIR}/shaders)
  file(MAKE_DIRECTORY ${shader_dir})
  set(shader_outputs)
  foreach(shader sem_march)
    set(source ${CMAKE_CURRENT_SOURCE_DIR}/vulkan/shaders/${shader}.comp)
    set(output ${shader_dir}/${shader}.spv.inc)
    add_custom_command(
      OUTPUT ${output}
      COMMAND ${GLSLC} -DUMBRA_GLSL -I${PROJECT_SOURCE_DIR} --target-env=vulkan1.1 -O -Werror
              -mfmt=c -MD -MF ${output}.d -o ${output} ${source}
      DEPENDS ${source}
      DEPFILE ${output}.d
      COMMENT "glslc ${shader}.comp"
      VERBATIM)
    list(APPEND shader_outputs ${output})
  endforeach()
  target_sources(umbra_kernels PRIVATE vulkan/gpu_device.cpp vulkan/vulkan_backend.cpp
                                       vulkan/shaders.cpp ${shader_outputs})
  target_include_directories(umbra_kernels PRIVATE ${shader_dir})
  target_compile_definitions(umbra_kernels PUBLIC UMBRA_HAVE_VULKAN=1)
  # Headers only: vk::raii::Context opens libvulkan.so.1 at run time.
  target_link_libraries(umbra_kernels PRIVATE Vulkan::Headers ${CMAKE_DL_LIBS})
endif()
