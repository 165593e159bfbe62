#pragma once
// The `joint` method: every footprint's roof fitted together with all the others to every signal
// by maximum likelihood. A path rises as it goes, so its lowest point inside a footprint is where
// it enters it: under a flat roof the signal is blocked iff its path enters some footprint below
// that footprint's roof. The sensor model (voxel/sensor_model.hpp, the voxel map's) gives each
// signal's likelihood of being received as it was if free against if blocked. Clutter from nearer
// buildings is part of the model instead of being filtered out: a path that a nearer roof
// already blocks says nothing about the roofs behind it. What no footprint explains (trees,
// buildings beyond the footprints) is a share of blocked signals per elevation, estimated from
// the signals whose path enters no footprint, in two classes when the clutter is mapped: the
// signals whose path passes under something the voxel map of the same signals holds outside
// the footprints (mapping/joint_clutter.hpp), and the others.
//
// Receiver-position error: an epoch's reported position is the truth plus one Gaussian draw
// (sigma per horizontal axis) shared by every signal of the epoch, so the likelihood of an epoch
// is a mixture over P candidate true positions spread over that Gaussian (equal weights: radii at
// the P quantiles of the Rayleigh distribution, angles on a golden-angle spiral turned by a keyed
// angle per epoch); a candidate inside a footprint weighs nothing (the receiver is in the
// street). The voxel map cannot do this: its rays are independent, so an epoch's shared offset
// is spread over all of them (docs/voxel.md, "Where the error comes from").
//
// Fit: coordinate ascent, one roof at a time on a grid of `step` metres, the others held. The
// first sweep starts from the state where each path speaks only for the first footprint it
// enters (the `first` occluder rule) and updates every roof from it; later sweeps go through the
// footprints in order until no roof moves. Each update is exact on the grid: an epoch's
// log-likelihood as a function of one roof is a step function with a step where one of its
// candidate paths enters that footprint.
#include <cmath>
#include <cstdint>
#include <vector>

#include "gnss/map_observations.hpp"
#include "kernels/backend.hpp"
#include "mapping/building_heights.hpp"
#include "mapping/footprint_signals.hpp"
#include "raster/building_footprints.hpp"
#include "voxel/footprint_roofs.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra::mapping {

struct JointSettings {
  double position_sigma_m = 0;  // per horizontal axis; 0: the reported positions are the truth
  // Per observation, its receiver's own sigma (a table's rx_sigma_h_m: `--position-sigma table`),
  // in place of position_sigma_m; an epoch takes its first row's. Empty: position_sigma_m.
  std::vector<double> row_sigma_h_m;
  int position_samples = 16;  // candidate positions per epoch when an epoch's sigma is > 0
  double step_m = 0.25;       // the roof grid
  // A roof stops a path of elevation el entering at z iff z < top - depth tan(el); depth is the
  // best of these (0: a flat roof; a pitched roof whose ridge is `depth` metres in from the wall
  // stops low paths that enter above the eaves, not steep ones). Ascending.
  std::vector<double> roof_depths_m{0, 1, 2, 3, 4, 5, 6};
  int max_sweeps = 20;
  // Cells (0: none): after the footprints' roofs, every footprint is cut into cells of this
  // size, each with its own flat roof, fitted the same way with a Laplace prior of
  // `cell_prior_m` around its footprint's flat roof; the footprint's height is the
  // `roof_percentile` of its cells' roofs (the 90th: a DSM-style LOD1 roof).
  double cell_m = 3;
  double cell_prior_m = 1.0;
  double roof_percentile = 90;
  std::uint64_t seed = 1;  // the per-epoch turn of the candidate pattern
  voxel::SensorModel sensor;
  // Clutter classes from the voxel map of the same signals (`--clutter map`): its columns at
  // least `clutter_margin_m` outside every footprint. Off: one class, by elevation only.
  bool clutter_map = true;
  double clutter_margin_m = 2.0;
  voxel::FootprintRoofSettings clutter_voxel;
  void validate() const;
};

struct JointFit {
  // Per footprint, `top`, in the receivers' height frame minus the signal settings' height
  // offset; no roof where the likelihood is highest below every path that enters the footprint
  // (no roof seen) or above every one (the roof is higher than any path tells). The band is the
  // profile-likelihood interval: every top within 1.92 of the maximum log-likelihood (95 % for
  // one parameter, were the signals independent).
  std::vector<RoofReading> roofs;
  std::vector<double> depth_m;  // per footprint: the depth of its best roof
  std::size_t epochs = 0;
  int sweeps = 0;
  std::size_t cells = 0;  // with cells: how many, and their sweeps
  int cell_sweeps = 0;
  // Wall time of the stages: the crossings of every candidate path, the footprints' roofs, and
  // with cells the cells' crossings and roofs.
  std::vector<double> seconds;
  int candidates = 1;                  // candidate positions per epoch
  std::uint64_t positions_inside = 0;  // candidate positions inside a footprint (weight 0)
  std::uint64_t epochs_inside = 0;     // epochs with every candidate inside: not used
  // The share of signals blocked by something that is not a footprint, per 5 degrees of
  // elevation from 0: of the signals clear of the clutter map (all of them without one), and of
  // those under it (empty without a map).
  std::vector<double> clutter, clutter_under_map;
  std::uint64_t signals_under_map = 0;  // signals whose path passes under the clutter map
};

// `signals` sets the paths as for the other methods (elevation cut, --max-rise, height offset);
// missing signals always count, with the sensor model's own likelihood. `clutter_map`: the
// height raster of the voxel map built with settings.clutter_voxel, when the caller has it
// already (the voxel baseline's); else it is built here when settings.clutter_map.
JointFit fit_joint_roofs(const gnss::MapObservations& obs, const raster::BuildingSet& buildings,
                         const SignalSettings& signals, const JointSettings& settings,
                         kernels::Backend& backend,
                         const voxel::HeightRaster* clutter_map = nullptr);

}  // namespace umbra::mapping
