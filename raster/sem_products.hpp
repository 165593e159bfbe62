#pragma once
// Per-cell quantities derived from one SEM (all its azimuths), and the SEM cube quantisation.
#include <cstdint>
#include <span>

namespace umbra::raster {

// Cube quantisation: 0.5° per step, rounded up so the stored mask never under-predicts
// blockage; negative angles are stored as 0; 255 is nodata.
constexpr double kCubeStepDeg = 0.5;
constexpr std::uint8_t kCubeNodata = 255;
constexpr float kFloatNodata = -9999.0f;
std::uint8_t quantise_mask(float elevation_deg);
inline double dequantise_mask(std::uint8_t value) { return value * kCubeStepDeg; }

// Sky-view factor of a horizontal surface: 1 - mean sin²(max(EL, 0)) (UMEP, SAGA).
double sky_view_factor(std::span<const float> elevation_deg);
// Visible-sky fraction: 1 - mean sin(max(EL, 0)) (Zakšek et al. 2011).
double visible_sky_fraction(std::span<const float> elevation_deg);
// Mean of the mask in degrees (negative angles kept).
double mean_mask(std::span<const float> elevation_deg);
// Share of azimuths whose mask is below cutoff_deg.
double open_sky_share(std::span<const float> elevation_deg, double cutoff_deg);

}  // namespace umbra::raster
