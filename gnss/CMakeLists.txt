# Parsers, time, geodesy and orbits: no raster dependency, so the fuzz targets link only this.
add_library(umbra_gnss_io
  time.cpp
  satellite.cpp
  geodesy.cpp
  ephemeris.cpp
  rinex_nav.cpp
  orbits.cpp
  sp3.cpp
  rinex_obs.cpp
  observations.cpp
  epoch_emitter.cpp
  gsdc.cpp
  smartloc.cpp
  observation_csv.cpp
  receiver_sigmas.cpp
  gnsslogger.cpp
  trajectory.cpp
  observation_binary.cpp
  sky_table.cpp)
target_link_libraries(umbra_gnss_io PUBLIC umbra_core Eigen3::Eigen PRIVATE umbra_options)

# GNSS on the DSM: receiver placement, visibility.
add_library(umbra_gnss dsm_frame.cpp map_observations.cpp visibility.cpp
                       visibility_csv.cpp)
target_link_libraries(umbra_gnss PUBLIC umbra_gnss_io umbra_raster PRIVATE umbra_options GDAL::GDAL)
