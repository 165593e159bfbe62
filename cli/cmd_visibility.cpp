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
#include "gnss/visibility_csv.hpp"

namespace umbra::cli {
namespace {

struct VisibilityOptions {
  std::string dsm;
  std::string observations;
  std::string output;
  std::string table;
  SemFlags sem;
};

void run_visibility(const VisibilityOptions& o, const GlobalOptions& global) {
  const kernels::SemSettings settings = o.sem.settings();
  const NamedPath inputs[] = {{"DSM", o.dsm}, {"OBSERVATIONS", o.observations}};
  const NamedPath outputs[] = {{"-o", o.output}, {"--table", o.table}};
  check_outputs_distinct(inputs, outputs);
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  dsm.min_max();
  const std::vector<gnss::Observation> observations = gnss::read_observations(o.observations);
  std::size_t without_cn0 = 0;
  for (const auto& obs : observations) without_cn0 += obs.received && !obs.has_cn0();
  if (without_cn0 > 0)
    log::warn(
        "{}: {} received rows carry no C/N0 (the file recorded none): they count as received "
        "and are left out of the C/N0 means",
        o.observations, without_cn0);
  auto backend = make_backend(global);
  const gnss::VisibilityResult r = gnss::predict_visibility(dsm, observations, settings, *backend);
  log::info("visibility: {} observations at {} receiver positions ({} SEMs), {} off the DSM",
            observations.size(), r.positions, r.positions, r.outside);
  if (!o.output.empty()) {
    write_text_file(o.output, [&](std::ostream& out) { gnss::write_visibility_rows_csv(out, r); });
    if (o.output != "-") log::info("wrote {}", o.output);
  }
  if (!o.table.empty()) {
    write_text_file(o.table, [&](std::ostream& out) { gnss::write_satellite_table_csv(out, r); });
    if (o.table != "-") log::info("wrote {}", o.table);
  } else {
    gnss::write_satellite_table_csv(std::cout, r);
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
