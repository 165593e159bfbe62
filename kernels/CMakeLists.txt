add_library(umbra_kernels
  sem_settings.cpp
  sem_rays.cpp
  max_pyramid.cpp
  cpu/sem_march.cpp
  cpu/sem_march_group.cpp
  cpu/sem_sweep.cpp
  cpu/cpu_backend.cpp)
target_link_libraries(umbra_kernels PUBLIC umbra_core TBB::tbb PRIVATE umbra_options)
