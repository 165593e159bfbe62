add_library(umbra_gnss
  time.cpp
  satellite.cpp
  geodesy.cpp
  ephemeris.cpp
  rinex_nav.cpp
  orbits.cpp
  sp3.cpp
  rinex_obs.cpp
  observations.cpp
  observation_csv.cpp
  dsm_frame.cpp
  visibility.cpp
  gnsslogger.cpp)
target_link_libraries(umbra_gnss PUBLIC umbra_raster Eigen3::Eigen PRIVATE umbra_options GDAL::GDAL)
