#pragma once
// The Google Smartphone Decimeter Challenge's "derived" table, device_gnss.csv (GSDC 2022 and
// 2023; what gnss_lib_py reads as its Android derived format): one row per signal with the Raw
// fields, the satellite's position and the phone's weighted-least-squares (WLS) fix.
#include <filesystem>
#include <functional>

#include "gnss/observations.hpp"

namespace umbra::gnss {

// True for a CSV whose header names utcTimeMillis, Svid, ConstellationType and Cn0DbHz.
bool is_gsdc_device_gnss(const std::filesystem::path& path);

// The observation table of such a file: epochs by utcTimeMillis, the L1-band C/N0 of each
// satellite, the receiver from the file's WLS position unless options give one.
ObservationStats observations_from_gsdc(const std::filesystem::path& path,
                                        const OrbitSource& orbits,
                                        const ObservationOptions& options,
                                        const std::function<void(const Observation&)>& sink);

}  // namespace umbra::gnss
