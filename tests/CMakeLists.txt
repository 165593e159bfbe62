add_library(umbra_test_support STATIC test_support.cpp)
target_link_libraries(umbra_test_support PUBLIC umbra_raster umbra_gnss GDAL::GDAL)
target_compile_definitions(umbra_test_support PUBLIC
  UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" UMBRA_BINARY="$<TARGET_FILE:umbra>")

include(GoogleTest)
# One executable per area; ctest labels: unit, golden, cli, and parity on every test case that
# runs the Vulkan backend wherever it sits (by name: *Parity*, *Vulkan*, or a /vulkan backend
# parameter), so that `ctest -L parity` is the GPU check.
set(UMBRA_PARITY_FILTER "*Parity*:*Vulkan*:*vulkan*")
function(umbra_test name label)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE umbra_test_support umbra_options GTest::gtest_main
                                        nlohmann_json::nlohmann_json)
  add_dependencies(${name} umbra)
  gtest_discover_tests(${name} TEST_FILTER "-${UMBRA_PARITY_FILTER}"
                       PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  gtest_discover_tests(${name} TEST_FILTER "${UMBRA_PARITY_FILTER}"
                       PROPERTIES LABELS "parity;${label}" DISCOVERY_TIMEOUT 60)
endfunction()

umbra_test(test_sem_analytic unit)
umbra_test(test_sem_reference unit)
umbra_test(test_sem_bulk golden)
umbra_test(test_cli cli)
umbra_test(test_sem_sweep unit)
umbra_test(test_sem_parity parity)
umbra_test(test_gpu_layout unit)
umbra_test(test_gnss_orbits unit)
umbra_test(test_gnss_obs unit)
umbra_test(test_gnss_visibility unit)
umbra_test(test_gnss_logger unit)
umbra_test(test_sim unit)
target_link_libraries(test_sim PRIVATE umbra_sim TBB::tbb)
umbra_test(test_sampling unit)
target_link_libraries(test_sampling PRIVATE umbra_sampling)
umbra_test(test_cli_sampling cli)
umbra_test(test_hardening cli)
umbra_test(test_gpu_commands unit)
umbra_test(test_core unit)
umbra_test(test_voxel unit)
target_link_libraries(test_voxel PRIVATE umbra_voxel octomap octomath)
umbra_test(test_voxel_rules unit)
target_link_libraries(test_voxel_rules PRIVATE umbra_voxel)
if(UMBRA_VULKAN)
  include(UmbraShaders)
  umbra_add_shader(test_gpu_commands test_add SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_add.comp)
endif()
