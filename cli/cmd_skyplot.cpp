// umbra skyplot: the SEM at a receiver with the satellite tracks of an observation table over a
// time span, coloured by C/N0, missing epochs marked (seed 003 Fig. 9).
#include <fmt/format.h>

#include <map>
#include <memory>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/observation_binary.hpp"
#include "raster/sem_points.hpp"
#include "raster/skyplot.hpp"

namespace umbra::cli {
namespace {

struct SkyplotOptions {
  std::string dsm, observations, output;
  double from_tow = -1, until_tow = -1;
  std::vector<std::string> satellites;
  SemFlags sem;
};

void run_skyplot(const SkyplotOptions& o, const GlobalOptions& global) {
  const kernels::SemSettings settings = o.sem.settings();
  const NamedPath inputs[] = {{"DSM", o.dsm}, {"OBSERVATIONS", o.observations}};
  const NamedPath outputs[] = {{"-o", o.output}};
  check_outputs_distinct(inputs, outputs);
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  const auto all = gnss::read_observations(o.observations);
  std::vector<const gnss::Observation*> chosen;
  for (const auto& obs : all) {
    const double tow = gnss::time_of_week(obs.time);
    if (o.from_tow >= 0 && tow < o.from_tow) continue;
    if (o.until_tow >= 0 && tow > o.until_tow) continue;
    if (!o.satellites.empty() &&
        std::find(o.satellites.begin(), o.satellites.end(), obs.sat.str()) == o.satellites.end())
      continue;
    chosen.push_back(&obs);
  }
  if (chosen.empty()) fail("{}: no observation in the chosen span and satellites", o.observations);
  // The SEM of the first receiver position; a moving receiver gets a warning.
  const gnss::Vec3 receiver = chosen.front()->receiver;
  double moved = 0;
  for (const auto* obs : chosen) moved = std::max(moved, (obs->receiver - receiver).norm());
  if (moved > 2.0)
    log::warn(
        "the receiver moves up to {:.0f} m in this span; the SEM is that of its first "
        "position",
        moved);
  const gnss::EcefToDsm to_dsm(dsm);
  const auto xy = to_dsm(receiver);
  const raster::WorldPoint point{"receiver", xy[0], xy[1]};
  auto backend = make_backend(global);
  const auto masks = raster::sem_at_points(dsm, std::span(&point, 1), settings, *backend);
  std::map<gnss::SatId, raster::SkyTrack> tracks;
  for (const auto* obs : chosen) {
    raster::SkyTrack& t = tracks[obs->sat];
    t.label = obs->sat.str();
    t.points.push_back({obs->az_deg, obs->el_deg, obs->cn0_dbhz, obs->received});
  }
  std::vector<raster::SkyTrack> list;
  for (auto& [sat, t] : tracks) list.push_back(std::move(t));
  raster::SkyplotStyle style;
  style.title =
      fmt::format("{} at ({:.1f}, {:.1f}): {} satellites",
                  std::filesystem::path(o.dsm).filename().string(), xy[0], xy[1], list.size());
  raster::write_skyplot_png(o.output, masks[0].elevation_deg, settings.azimuth_step_deg, style,
                            list);
  log::info("wrote {}", o.output);
}

}  // namespace

void add_skyplot_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<SkyplotOptions>();
  CLI::App* cmd = app.add_subcommand(
      "skyplot",
      "Skyplot of the SEM at the receiver of an observation table with every satellite's track\n"
      "over a time span, dots coloured by C/N0, missing epochs as grey crosses (seed 003 Fig. 9).\n"
      "  umbra skyplot dsm.tif obs.csv -o sky.png --from 126700 --until 126800");
  cmd->add_option("dsm", o->dsm, "DSM")->required();
  cmd->add_option("observations", o->observations, "Observation CSV as `umbra obs` writes it")
      ->required();
  cmd->add_option("-o,--output", o->output, "PNG")->required();
  cmd->add_option("--from", o->from_tow, "First GPS time of week to draw, s (default: all)")
      ->check(finite_in(-1, 604800, "s"));
  cmd->add_option("--until", o->until_tow, "Last GPS time of week to draw, s")
      ->check(finite_in(-1, 604800, "s"));
  cmd->add_option("--sat", o->satellites, "Only these satellites (G05,E11,...)")->delimiter(',');
  add_sem_flags(cmd, o->sem);
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_skyplot(*o, global);
  });
}

}  // namespace umbra::cli
