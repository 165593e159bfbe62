// umbra: GNSS signal blockage in cities as grid computation.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.hpp"
#include "core/allocator_tuning.hpp"
#include "core/error.hpp"
#include "core/printable.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  tune_allocator_for_tiles();
  CLI::App app{
      "umbra - GNSS signal blockage from city DSMs.\n"
      "Conventions: metres, degrees, azimuth clockwise from grid north, elevation above the "
      "horizontal;\nworld coordinates are in the DSM's projected CRS. See README.md and docs/."};
  app.require_subcommand(1);
  app.fallthrough();  // global flags may follow the subcommand
  app.set_version_flag("--version", "umbra 0.1.0");
  cli::GlobalOptions global;
  cli::add_global_options(app, global);
  cli::add_sem_command(app, global);
  cli::add_convert_command(app, global);
  cli::add_info_command(app, global);
  cli::add_devices_command(app, global);
  cli::add_bench_command(app, global);
  cli::add_obs_command(app, global);
  cli::add_visibility_command(app, global);
  cli::add_skyplot_command(app, global);
  cli::add_simulate_command(app, global);
  cli::add_sampling_command(app, global);
  cli::add_voxel_command(app, global);
  cli::add_heights_command(app, global);
  cli::add_context_command(app, global);
  cli::add_shadowmatch_command(app, global);
  cli::add_tiles_command(app, global);
  cli::add_roadside_command(app, global);
  cli::add_mosaic_command(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error; CLI11's exit code says which kind of usage error.
    std::fprintf(stderr, "umbra: error: %s (see --help)\n", printable(e.what()).c_str());
    return e.get_exit_code();
  } catch (const Error& e) {
    std::fprintf(stderr, "umbra: error: %s\n", printable(e.what()).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "umbra: unexpected error: %s\n", printable(e.what()).c_str());
    return 2;
  }
  return 0;
}
