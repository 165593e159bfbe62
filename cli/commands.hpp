#pragma once
// One registration function per subcommand; each file holds the flags of one verb and a run
// step that only translates them into one library call.
#include <CLI/CLI.hpp>

namespace umbra::cli {

struct GlobalOptions {
  int threads = 0;  // 0: all cores
  std::string backend = "cpu";
  bool quiet = false;
};

// Applies the global flags; every subcommand calls it first (CLI11 runs subcommand callbacks
// before the parent's).
void apply_global_options(const GlobalOptions& global);

void add_sem_command(CLI::App& app, const GlobalOptions& global);
void add_convert_command(CLI::App& app, const GlobalOptions& global);
void add_info_command(CLI::App& app, const GlobalOptions& global);

}  // namespace umbra::cli
