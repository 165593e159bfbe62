// umbra visibility: SEM-predicted line of sight against what the receiver really got.
#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/observation_binary.hpp"
#include "gnss/visibility.hpp"

namespace umbra::cli {
namespace {

struct VisibilityOptions {
  std::string dsm;
  std::string observations;
  std::string output;
  std::string table;
  SemFlags sem;
};

const char* name(gnss::Predicted p) {
  switch (p) {
    case gnss::Predicted::los:
      return "los";
    case gnss::Predicted::blocked:
      return "blocked";
    default:
      return "outside";
  }
}

void write_rows(std::ostream& out, const gnss::VisibilityResult& r) {
  out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,x,y,mask_deg,predicted,received\n";
  for (const gnss::VisibilityRow& row : r.rows) {
    const gnss::Observation& o = *row.obs;
    out << fmt::format("{},{:.3f},{},{:.4f},{:.4f},{},{:.3f},{:.3f},{},{},{}\n",
                       gnss::gps_week(o.time), gnss::time_of_week(o.time), o.sat.str(), o.az_deg,
                       o.el_deg, o.has_cn0() ? fmt::format("{:.2f}", o.cn0_dbhz) : "", row.x, row.y,
                       std::isnan(row.mask_deg) ? "" : fmt::format("{:.3f}", row.mask_deg),
                       name(row.predicted), o.missing() ? 0 : 1);
  }
}

std::string mean_or_empty(double sum, std::uint64_t n) {
  return n > 0 ? fmt::format("{:.2f}", sum / static_cast<double>(n)) : "";
}

void write_table(std::ostream& out, const gnss::VisibilityResult& r) {
  out << "sat,epochs,received,observation_rate_pct,below_mask_pct,received_below_mask,"
         "cn0_above_mask_dbhz,cn0_below_mask_dbhz\n";
  for (const gnss::SatelliteVisibility& s : r.satellites) {
    const double n = static_cast<double>(s.rows);
    out << fmt::format("{},{},{},{:.1f},{:.1f},{},{},{}\n", s.sat.str(), s.rows, s.received,
                       100.0 * static_cast<double>(s.received) / n,
                       100.0 * static_cast<double>(s.below_mask) / n, s.received_below,
                       mean_or_empty(s.cn0_sum_above, s.cn0_above),
                       mean_or_empty(s.cn0_sum_below, s.cn0_below));
  }
}

void run_visibility(const VisibilityOptions& o, const GlobalOptions& global) {
  const kernels::SemSettings settings = o.sem.settings();
  const NamedPath inputs[] = {{"DSM", o.dsm}, {"OBSERVATIONS", o.observations}};
  const NamedPath outputs[] = {{"-o", o.output}, {"--table", o.table}};
  check_outputs_distinct(inputs, outputs);
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  dsm.min_max();
  const std::vector<gnss::Observation> observations = gnss::read_observations(o.observations);
  auto backend = make_backend(global);
  const gnss::VisibilityResult r = gnss::predict_visibility(dsm, observations, settings, *backend);
  log::info("visibility: {} observations at {} receiver positions ({} SEMs), {} off the DSM",
            observations.size(), r.positions, r.positions, r.outside);
  if (!o.output.empty()) {
    write_text_file(o.output, [&](std::ostream& out) { write_rows(out, r); });
    if (o.output != "-") log::info("wrote {}", o.output);
  }
  if (!o.table.empty()) {
    write_text_file(o.table, [&](std::ostream& out) { write_table(out, r); });
    if (o.table != "-") log::info("wrote {}", o.table);
  } else {
    write_table(std::cout, r);
  }
}

}  // namespace

void add_visibility_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<VisibilityOptions>();
  CLI::App* cmd = app.add_subcommand(
      "visibility",
      "Seed 003, Section 3: the SEM at every receiver position of an observation table (each\n"
      "distinct position once) and every observation predicted line-of-sight (above the mask)\n"
      "or blocked; the per-satellite table (observation rate, share of epochs below the mask,\n"
      "mean C/N0 above and below it) goes to stdout or --table.\n"
      "  umbra obs rover.obs --nav brdc.n -o obs.csv\n"
      "  umbra visibility dsm.tif obs.csv -o predicted.csv --table satellites.csv");
  cmd->add_option("dsm", o->dsm, "DSM (projected CRS in metres; receivers are transformed to it)")
      ->required();
  cmd->add_option("observations", o->observations, "Observation CSV as `umbra obs` writes it")
      ->required();
  cmd->add_option("-o,--output", o->output,
                  "Per-observation CSV (adds x,y in the DSM's CRS, mask_deg, predicted "
                  "los|blocked|outside, received)");
  cmd->add_option("--table", o->table, "Per-satellite CSV instead of stdout");
  add_sem_flags(cmd, o->sem);
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_visibility(*o, global);
  });
}

}  // namespace umbra::cli
