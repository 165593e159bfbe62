#include "sim/simulator.hpp"

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <unordered_map>

#include "core/angles.hpp"
#include "core/counter_rng.hpp"
#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "gnss/dsm_frame.hpp"
#include "raster/sem_points.hpp"

namespace umbra::sim {
namespace {

// Keyed random streams (see CounterRng): each draw of a row is addressed by (stream, receiver,
// step, satellite), each position error by (stream, receiver, step, axis).
constexpr std::uint64_t kNlosStream = 1, kNlosLossStream = 2, kNoiseStream = 3, kPositionStream = 4;

// The SEMs of the distinct receiver cells, flattened: cell-major, azimuth-minor.
struct CellMasks {
  int azimuths = 0;
  std::vector<float> elevation, distance;
  std::vector<double> ground;  // DSM height of each cell
};

std::string receiver_name(const ReceiverPlan& plan, std::uint32_t r) {
  return r < plan.names.size() ? plan.names[r] : std::to_string(r);
}

}  // namespace

SimulationStats simulate(const raster::RasterSource& dsm, const gnss::SkyTable& sky,
                         const ReceiverPlan& plan, const SimulationSettings& settings,
                         kernels::Backend& backend,
                         const std::function<void(std::span<const SimulatedObservation>)>& sink) {
  settings.sem.validate();
  settings.model.validate("signal model");
  if (!(settings.cutoff_deg >= -5 && settings.cutoff_deg < 90))
    fail("--cutoff must be in [-5, 90) degrees (got {})", settings.cutoff_deg);
  const raster::Georef& g = dsm.georef();
  SimulationStats stats;
  stats.epochs = plan.epochs.size();

  // One SEM per distinct DSM cell.
  const auto t_sem = std::chrono::steady_clock::now();
  std::unordered_map<std::int64_t, std::uint32_t> cell_index;
  std::vector<std::uint32_t> cell_of_epoch(plan.epochs.size());
  std::vector<raster::WorldPoint> points;
  for (std::size_t i = 0; i < plan.epochs.size(); ++i) {
    const ReceiverEpoch& e = plan.epochs[i];
    const CellIndex c = g.transform.cell_at(e.x, e.y);
    if (c.row < 0 || c.col < 0 || c.row >= g.height || c.col >= g.width)
      fail("{}: receiver {} at ({:.3f}, {:.3f}) lies outside the DSM", dsm.path().string(),
           receiver_name(plan, e.receiver), e.x, e.y);
    const auto [it, fresh] =
        cell_index.try_emplace(c.row * g.width + c.col, static_cast<std::uint32_t>(points.size()));
    if (fresh) points.push_back({receiver_name(plan, e.receiver), e.x, e.y});
    cell_of_epoch[i] = it->second;
  }
  {
    // Cells in raster order, so that each SEM batch reads a compact band of the DSM.
    std::vector<std::pair<std::int64_t, std::uint32_t>> by_cell;
    by_cell.reserve(cell_index.size());
    for (const auto& [key, index] : cell_index) by_cell.emplace_back(key, index);
    std::sort(by_cell.begin(), by_cell.end());
    std::vector<std::uint32_t> renumber(points.size());
    std::vector<raster::WorldPoint> sorted(points.size());
    for (std::uint32_t k = 0; k < by_cell.size(); ++k) {
      renumber[by_cell[k].second] = k;
      sorted[k] = std::move(points[by_cell[k].second]);
    }
    points = std::move(sorted);
    for (std::uint32_t& c : cell_of_epoch) c = renumber[c];
  }
  CellMasks masks;
  masks.azimuths = settings.sem.azimuth_count();
  const double mask_bytes = static_cast<double>(points.size()) * masks.azimuths * 8.0;
  if (mask_bytes > 8.0 * (1ull << 30))
    fail(
        "{} distinct receiver cells need {:.1f} GiB of elevation masks: use a smaller box, fewer "
        "receivers or a coarser --azimuth-step",
        points.size(), mask_bytes / (1ull << 30));
  stats.sem_cells = points.size();
  masks.elevation.resize(points.size() * masks.azimuths);
  masks.distance.resize(points.size() * masks.azimuths);
  masks.ground.resize(points.size());
  constexpr std::size_t kSemBatch = 4096;  // bounds the per-point vectors alive at once
  for (std::size_t first = 0; first < points.size(); first += kSemBatch) {
    const std::size_t n = std::min(kSemBatch, points.size() - first);
    const std::vector<raster::PointMask> batch =
        raster::sem_at_points(dsm, std::span(points).subspan(first, n), settings.sem, backend);
    for (std::size_t i = 0; i < n; ++i) {
      std::copy(batch[i].elevation_deg.begin(), batch[i].elevation_deg.end(),
                masks.elevation.begin() + (first + i) * masks.azimuths);
      std::copy(batch[i].horizon_distance_m.begin(), batch[i].horizon_distance_m.end(),
                masks.distance.begin() + (first + i) * masks.azimuths);
      masks.ground[first + i] = batch[i].ground_m;
    }
  }
  stats.sem_seconds = seconds_since(t_sem);

  // Unit-variance position-error processes: first-order Gauss-Markov along each receiver's
  // epochs (white when the correlation time is 0 or the receivers are one-off random draws).
  const auto t_signal = std::chrono::steady_clock::now();
  const CounterRng rng(settings.seed);
  const SignalModel& model = settings.model;
  const double phi = model.position_correlation_s > 0 && plan.rate_s > 0
                         ? std::exp(-plan.rate_s / model.position_correlation_s)
                         : 0.0;
  const double innovation = std::sqrt(1.0 - phi * phi);
  std::vector<std::array<float, 3>> unit_error(plan.epochs.size());
  {
    std::unordered_map<std::uint32_t, std::array<double, 3>> last;
    for (std::size_t i = 0; i < plan.epochs.size(); ++i) {
      const ReceiverEpoch& e = plan.epochs[i];
      std::array<double, 3> u;
      const auto it = last.find(e.receiver);
      for (int axis = 0; axis < 3; ++axis) {
        const double w = rng.normal(kPositionStream, e.receiver, e.step, axis);
        u[axis] = it == last.end() || phi == 0 ? w : phi * it->second[axis] + innovation * w;
      }
      if (phi != 0) last[e.receiver] = u;
      unit_error[i] = {static_cast<float>(u[0]), static_cast<float>(u[1]),
                       static_cast<float>(u[2])};
    }
  }

  // The SEM marches grid azimuths; satellites come in true azimuths.
  const double convergence = gnss::dsm_grid_convergence_deg(dsm);

  // True positions through PROJ (one transform per distinct position and thread); the reported
  // position adds its east/north/up error in ECEF with the rotation at the DSM's centre (over a
  // tile it turns by hundredths of a degree: micrometres on a metre-sized error).
  struct Placement {
    std::unique_ptr<gnss::EcefToDsm> frame;
    double x = NAN, y = NAN, z = NAN;
    gnss::Vec3 truth = gnss::Vec3::Zero();
  };
  tbb::enumerable_thread_specific<Placement> placements(
      [&] { return Placement{std::make_unique<gnss::EcefToDsm>(dsm)}; });
  const Eigen::Matrix3d enu_to_ecef =
      gnss::enu_rotation(
          gnss::geodetic_from_ecef(placements.local().frame->to_ecef(
              g.transform.col_centre_x(g.width / 2), g.transform.row_centre_y(g.height / 2), 0.0)))
          .transpose();
  tbb::enumerable_thread_specific<std::vector<gnss::SkyDirection>> directions;

  const auto run_epoch = [&](std::size_t i, std::vector<SimulatedObservation>& rows) {
    const ReceiverEpoch& e = plan.epochs[i];
    const std::uint32_t cell = cell_of_epoch[i];
    std::vector<gnss::SkyDirection>& dirs = directions.local();
    sky.directions_at(e.time, settings.cutoff_deg, dirs);
    const std::size_t first = rows.size();
    std::size_t not_los = 0;
    for (const gnss::SkyDirection& d : dirs) {
      const int a = settings.sem.nearest_azimuth(d.az_deg - convergence);
      const std::size_t k = static_cast<std::size_t>(cell) * masks.azimuths + a;
      const SignalDraws draws{rng.uniform(kNlosStream, e.receiver, e.step, d.satellite),
                              rng.normal(kNlosLossStream, e.receiver, e.step, d.satellite),
                              rng.normal(kNoiseStream, e.receiver, e.step, d.satellite)};
      const SignalOutcome out =
          simulate_signal(model, d.el_deg, masks.elevation[k], masks.distance[k], draws);
      not_los += out.state != SignalState::los;
      SimulatedObservation row;
      row.obs.time = e.time;
      row.obs.sat = sky.satellites()[d.satellite];
      row.obs.az_deg = d.az_deg;
      row.obs.el_deg = d.el_deg;
      row.obs.cn0_dbhz = out.cn0_dbhz;
      row.obs.received = !std::isnan(out.cn0_dbhz);  // below the floor: not received
      row.state = out.state;
      row.mask_deg = masks.elevation[k];
      row.receiver = e.receiver;
      rows.push_back(row);
    }
    // The reported position: horizontal error widening with the share of blocked sky.
    const double share = dirs.empty() ? 0.0 : static_cast<double>(not_los) / dirs.size();
    const double sigma_h = model.position_sigma_open_m +
                           (model.position_sigma_canyon_m - model.position_sigma_open_m) * share;
    const double east = sigma_h * unit_error[i][0], north = sigma_h * unit_error[i][1];
    const double up = model.position_sigma_vertical_m * unit_error[i][2];
    const double z = masks.ground[cell] + settings.sem.observer_height_m;
    Placement& place = placements.local();
    if (e.x != place.x || e.y != place.y || z != place.z) {
      place.truth = place.frame->to_ecef(e.x, e.y, z);
      place.x = e.x, place.y = e.y, place.z = z;
    }
    const gnss::Vec3 truth = place.truth;
    const gnss::Vec3 reported = truth + enu_to_ecef * gnss::Vec3(east, north, up);
    for (std::size_t r = first; r < rows.size(); ++r) {
      rows[r].truth = truth;
      rows[r].obs.receiver = reported;
      rows[r].sigma_h_m = static_cast<float>(sigma_h);
      rows[r].sigma_v_m = static_cast<float>(model.position_sigma_vertical_m);
    }
  };

  // Blocks of epochs run in parallel; their rows reach the sink in plan order.
  constexpr std::size_t kBlock = 2048, kBlocksPerRound = 64;
  const std::size_t block_count = (plan.epochs.size() + kBlock - 1) / kBlock;
  Progress progress("simulating", plan.epochs.size());
  std::vector<std::vector<SimulatedObservation>> round(kBlocksPerRound);
  for (std::size_t b0 = 0; b0 < block_count; b0 += kBlocksPerRound) {
    const std::size_t blocks = std::min(kBlocksPerRound, block_count - b0);
    tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t j) {
      std::vector<SimulatedObservation>& rows = round[j];
      rows.clear();
      const std::size_t first = (b0 + j) * kBlock;
      const std::size_t last = std::min(first + kBlock, plan.epochs.size());
      for (std::size_t i = first; i < last; ++i) run_epoch(i, rows);
      progress.advance(last - first);
    });
    for (std::size_t j = 0; j < blocks; ++j) {
      for (const SimulatedObservation& r : round[j]) {
        ++stats.by_state[r.state];
        stats.received += !r.obs.missing();
      }
      stats.rows += round[j].size();
      sink(round[j]);
    }
  }
  progress.finish();
  stats.signal_seconds = seconds_since(t_signal);
  return stats;
}

void write_simulated_csv_header(std::ostream& out) {
  out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,state,true_x,true_y,true_z,"
         "mask_deg,receiver,rx_sigma_h_m,rx_sigma_v_m\n";
}

void write_simulated_csv_rows(std::ostream& out, std::span<const SimulatedObservation> rows,
                              const ReceiverPlan& plan) {
  // Formatting costs more than the simulation: chunks are formatted in parallel, written in
  // order.
  constexpr std::size_t kChunk = 4096;
  std::vector<fmt::memory_buffer> chunks((rows.size() + kChunk - 1) / kChunk);
  tbb::parallel_for(std::size_t{0}, chunks.size(), [&](std::size_t c) {
    fmt::memory_buffer& buffer = chunks[c];
    const auto to = std::back_inserter(buffer);
    for (const SimulatedObservation& r :
         rows.subspan(c * kChunk, std::min(kChunk, rows.size() - c * kChunk))) {
      const gnss::Observation& o = r.obs;
      fmt::format_to(to, "{},{:.3f},{},{:.4f},{:.4f},", gnss::gps_week(o.time),
                     gnss::time_of_week(o.time), o.sat.str(), o.az_deg, o.el_deg);
      if (!o.missing()) fmt::format_to(to, "{:.2f}", o.cn0_dbhz);
      fmt::format_to(to, ",{:.3f},{:.3f},{:.3f},{},{:.3f},{:.3f},{:.3f},{:.3f},", o.receiver.x(),
                     o.receiver.y(), o.receiver.z(), to_string(r.state), r.truth.x(), r.truth.y(),
                     r.truth.z(), r.mask_deg);
      if (r.receiver < plan.names.size())
        fmt::format_to(to, "{},", plan.names[r.receiver]);
      else
        fmt::format_to(to, "{},", r.receiver);  // random receivers: their number
      fmt::format_to(to, "{:.3f},{:.3f}\n", r.sigma_h_m, r.sigma_v_m);
    }
  });
  for (const fmt::memory_buffer& b : chunks)
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

}  // namespace umbra::sim
