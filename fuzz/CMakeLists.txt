# libFuzzer targets for every parser (clang only; scripts/fuzz.sh builds and runs them).
foreach(target fuzz_rinex_nav fuzz_rinex_obs fuzz_sp3 fuzz_gnsslogger fuzz_observation_csv
               fuzz_smartloc)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE umbra_gnss_io umbra_options)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
