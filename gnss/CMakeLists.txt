add_library(umbra_gnss
  time.cpp
  satellite.cpp
  geodesy.cpp
  ephemeris.cpp
  rinex_nav.cpp
  orbits.cpp
  sp3.cpp
  rinex_obs.cpp
  observations.cpp)
target_link_libraries(umbra_gnss PUBLIC umbra_core Eigen3::Eigen PRIVATE umbra_options)
