#pragma once
// The evidence of the joint roof fit (mapping/joint_roofs.hpp): every candidate path of every
// epoch with the footprints it enters, its signal's log-likelihood ratio (with the clutter
// share of its elevation), and the same read per cell of the footprints.
#include <cstdint>
#include <span>
#include <vector>

#include "gnss/map_observations.hpp"
#include "kernels/backend.hpp"
#include "mapping/footprint_signals.hpp"
#include "mapping/joint_roofs.hpp"
#include "raster/building_footprints.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::mapping {

// The clutter shares' elevation bands: 5 degrees each from 0.
inline constexpr std::size_t kClutterBands = 18;

// Every candidate path of every epoch, grouped by epoch (then candidate), with its crossings.
struct JointEvidence {
  std::size_t epochs = 0;
  int candidates = 1;
  std::vector<std::uint32_t> epoch_first;     // epochs + 1 offsets into the paths
  std::vector<std::uint16_t> candidate;       // per path
  std::vector<float> blocked_log_ratio;       // per path: log P(z | blocked) - log P(z | free)
  std::vector<float> tan_el;                  // per path
  std::vector<double> x, y;                   // per path: the candidate position
  std::vector<float> dir_x, dir_y, z0;        // per path: its direction, and height at the start
  std::vector<std::uint32_t> crossing_first;  // paths + 1 offsets into the crossings
  std::vector<std::uint32_t> footprint;       // per crossing: the footprint, or cell, entered
  std::vector<float> height_m;                // per crossing: where the path enters it
  std::vector<std::uint8_t> inside;           // per (epoch, candidate): weight 0
  // Per clutter class (clear, under the clutter map) and elevation band, class-major: the share
  // blocked by no footprint.
  std::vector<double> clutter;
};

// The epochs of `obs` (its (time, receiver) pairs), each with settings.position_samples
// candidate positions (one, the reported, without a sigma); every candidate path through the
// footprint crossing kernel of `backend`; the clutter share per class and elevation from the
// signals whose path enters no footprint. `under_clutter`: per observation, 1 where its path
// passes under the clutter map (mapping/joint_clutter.hpp); empty: one class.
JointEvidence gather_joint_evidence(const gnss::MapObservations& obs,
                                    const raster::BuildingSet& buildings,
                                    const SignalSettings& signals, const JointSettings& settings,
                                    kernels::Backend& backend,
                                    std::span<const std::uint8_t> under_clutter = {});

// Every footprint cut into cells of `cell` metres (the cells of a grid over the footprints' box
// whose centres are inside it; a footprint with none is one cell of its own), and the evidence
// read per cell: a path that enters a footprint enters each of its cells that it crosses from
// there on, at the height where it crosses into that cell.
struct JointCells {
  std::vector<std::uint32_t> footprint;  // per cell
  JointEvidence evidence;
};

// `ceiling[f]`: the height above which a path is not followed through footprint f's cells.
// Takes the footprints' evidence over (its paths move into the cells').
JointCells split_joint_cells(JointEvidence evidence,
                             const std::vector<raster::PlanPolygon>& polygons,
                             const std::vector<double>& ceiling, double cell);

}  // namespace umbra::mapping
