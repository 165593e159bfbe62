// umbra context OBS: indoor / intermediate / outdoor context per epoch from the signals' C/N0
// (seed 001, Section 5): numSNR25 and sumSNR25, the paper's HMM, Viterbi and forward-backward.
#include <fmt/format.h>

#include <array>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/time.hpp"
#include "positioning/context_epochs.hpp"
#include "positioning/context_hmm.hpp"
#include "positioning/context_logs.hpp"
#include "positioning/context_model.hpp"
#include "positioning/context_plot.hpp"

namespace umbra::cli {
namespace {

struct ContextOptions {
  std::string observations, output, plot, config, systems;
  double max_gap_s = 10.0;
  int max_plot_sequences = 8;
  bool print_config = false;
};

std::string checked_systems(const std::string& text) {
  std::string letters;
  for (char c : text) {
    if (c == ',' || c == ' ') continue;
    if (!gnss::system_from_letter(c))
      fail("--systems '{}': '{}' is not a system letter (G, R, E, C, J, S, I)", text, c);
    letters += c;
  }
  if (!text.empty() && letters.empty()) fail("--systems '{}' names no system", text);
  return letters;
}

void run_context(const ContextOptions& o) {
  positioning::ContextModel model;
  if (!o.config.empty()) model = positioning::read_context_model(o.config);
  if (o.print_config) {
    std::cout << positioning::context_model_json(model) << '\n';
    return;
  }
  if (o.observations.empty()) fail("context: OBSERVATIONS is required (or --print-config)");
  const NamedPath inputs[] = {{"OBSERVATIONS", o.observations}, {"--config", o.config}};
  const NamedPath outputs[] = {{"-o", o.output}, {"--plot", o.plot}};
  check_outputs_distinct(inputs, outputs);
  if (!o.plot.empty()) check_seekable_output(o.plot, "--plot");
  const std::string systems = checked_systems(o.systems);

  gnss::ReceiverColumn receivers;
  auto log_rows = positioning::received_signals_of_log(o.observations);
  const std::vector<gnss::Observation> table =
      log_rows ? std::move(*log_rows) : gnss::read_observations(o.observations, &receivers);
  const auto sequences =
      positioning::context_sequences(table, receivers, model.threshold_dbhz, o.max_gap_s, systems);
  const auto inferences = positioning::infer_sequences(model, sequences);
  std::array<std::size_t, positioning::kContextStates> counts{};
  std::size_t epochs = 0;
  for (const auto& inference : inferences) {
    for (const auto s : inference.viterbi) ++counts[static_cast<int>(s)];
    epochs += inference.viterbi.size();
  }

  write_text_file(o.output.empty() ? "-" : o.output, [&](std::ostream& out) {
    out << "receiver,gps_week,tow_s,num_snr25,sum_snr25,state,p_indoor,p_intermediate,"
           "p_outdoor\n";
    for (std::size_t q = 0; q < sequences.size(); ++q)
      for (std::size_t k = 0; k < sequences[q].epochs.size(); ++k) {
        const auto& e = sequences[q].epochs[k];
        const auto& p = inferences[q].posterior[k];
        out << fmt::format("{},{},{:.3f},{},{:.2f},{},{:.6f},{:.6f},{:.6f}\n",
                           sequences[q].receiver, gnss::gps_week(e.time),
                           gnss::time_of_week(e.time), e.features.num_snr25, e.features.sum_snr25,
                           positioning::context_state_name(inferences[q].viterbi[k]), p[0], p[1],
                           p[2]);
      }
  });
  if (!o.plot.empty())
    positioning::write_context_timeline_png(o.plot, sequences, inferences,
                                            static_cast<std::size_t>(o.max_plot_sequences));
  log::info("context: {} epochs in {} sequences: {} indoor, {} intermediate, {} outdoor", epochs,
            sequences.size(), counts[0], counts[1], counts[2]);
}

}  // namespace

void add_context_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ContextOptions>();
  CLI::App* cmd = app.add_subcommand(
      "context",
      "Indoor / intermediate / outdoor context per epoch (seed 001, Section 5): numSNR25 and\n"
      "sumSNR25 (the count and the summed C/N0 of the signals at >= 25 dB-Hz) feed a 3-state\n"
      "HMM with the paper's transition matrix, Gaussian emissions and initial probabilities;\n"
      "state from Viterbi, p_* from forward-backward over each receiver's sequence.\n"
      "  umbra context walk.csv -o context.csv --plot context.png\n"
      "  umbra context gnss_log.txt --systems G,R -o context.csv   (a GnssLogger log as it is)\n"
      "  umbra context log.csv --systems G,R --config model.json -o context.csv\n"
      "  umbra context --print-config > model.json");
  cmd->add_option("observations", o->observations,
                  "Observation table (umbra obs / simulate, .csv or .bin; a 'receiver' column "
                  "gives one sequence per receiver), or a GnssLogger log or RINEX observation "
                  "file read directly (no orbits needed)");
  cmd->add_option("-o,--output", o->output,
                  "CSV: receiver,gps_week,tow_s,num_snr25,sum_snr25,state,p_indoor,"
                  "p_intermediate,p_outdoor (default: stdout)");
  cmd->add_option("--plot", o->plot, "Timeline PNG (Fig. 18): probabilities and Viterbi state");
  cmd->add_option("--max-plot-sequences", o->max_plot_sequences,
                  "At most this many sequences in --plot")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--config", o->config,
                  "JSON model overriding the paper's (keys: threshold_dbhz, transition, initial, "
                  "num_snr25, sum_snr25; see docs/context.md)");
  cmd->add_flag("--print-config", o->print_config, "Print the model in effect as JSON and exit");
  cmd->add_option("--max-gap", o->max_gap_s,
                  "A receiver silent for longer starts a new sequence, s")
      ->check(finite_in(0.001, 1e7, "s"))
      ->capture_default_str();
  cmd->add_option("--systems", o->systems,
                  "Count only these systems' signals, e.g. G,R (the paper's GPS + GLONASS); "
                  "default all");
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_context(*o);
  });
}

}  // namespace umbra::cli
