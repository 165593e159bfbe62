add_library(umbra_kernels
  sem_settings.cpp
  sem_request.cpp
  sem_rays.cpp
  max_pyramid.cpp
  backend_select.cpp
  cpu/sem_march.cpp
  cpu/sem_march_group.cpp
  cpu/sem_sweep.cpp
  cpu/voxel_rays.cpp
  cpu/footprint_rays.cpp
  cpu/footprint_grid.cpp
  cpu/cpu_backend.cpp)
# The voxel maths must be the shader's bit for bit: no fused multiply-adds on any -march.
set_source_files_properties(cpu/voxel_rays.cpp cpu/footprint_rays.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(umbra_kernels PUBLIC umbra_core TBB::tbb PRIVATE umbra_options)
# File by file: the generated SPIR-V sources each define kWords, and the -ffp-contract=off files
# must not share a translation unit with code compiled otherwise.
set_target_properties(umbra_kernels PROPERTIES UNITY_BUILD OFF)

if(UMBRA_VULKAN)
  include(UmbraShaders)
  umbra_add_shader(umbra_kernels sem_march)
  umbra_add_shader(umbra_kernels voxel_noisy_or)
  umbra_add_shader(umbra_kernels voxel_octomap)
  umbra_add_shader(umbra_kernels footprint_rays)
  target_sources(umbra_kernels PRIVATE vulkan/gpu_device.cpp vulkan/vulkan_backend.cpp
                                       vulkan/voxel_rays_vulkan.cpp
                                       vulkan/footprint_rays_vulkan.cpp)
  target_compile_definitions(umbra_kernels PUBLIC UMBRA_HAVE_VULKAN=1)
  # Headers only: vk::raii::Context opens libvulkan.so.1 at run time.
  target_link_libraries(umbra_kernels PRIVATE Vulkan::Headers ${CMAKE_DL_LIBS})
endif()
