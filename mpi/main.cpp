// umbra-mpi: `umbra voxel` with the map split over MPI ranks by x/y tile (voxel/ranks.hpp,
// docs/scale.md). Rank 0 writes every output, the same bytes as one umbra process.
//   mpirun -np 4 umbra-mpi voxel sim.csv --like dsm.tif --origin auto -o map.bt
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.hpp"
#include "core/allocator_tuning.hpp"
#include "core/error.hpp"
#include "core/printable.hpp"
#include "mpi/mpi_rank_group.hpp"

namespace {

// A RankFailure (one rank's error inside the split run) leaves the others waiting in a
// collective: it aborts them all (mpirun then exits non-zero). Any other error comes before the
// split (the same on every rank), is agreed on by all ranks, or comes from rank 0's writing
// after it: rank 0 says it once and every rank leaves normally.
int abort_job(const char* what) {
  std::fprintf(stderr, "umbra-mpi: error: %s\n", umbra::printable(what).c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  return 1;
}

int leave(int rank, const char* kind, const char* what) {
  if (rank == 0) std::fprintf(stderr, "umbra-mpi: %s: %s\n", kind, umbra::printable(what).c_str());
  MPI_Finalize();
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace umbra;
  MPI_Init(&argc, &argv);
  tune_allocator_for_tiles();
  mpi::MpiRankGroup group;
  CLI::App app{
      "umbra-mpi - umbra voxel over MPI ranks: the map's 256 x 256-voxel tiles are dealt to the\n"
      "ranks, each reads its share of the tables and sends each ray to the ranks whose tiles it\n"
      "crosses; rank 0 writes the outputs, the same bytes as one umbra process (docs/scale.md).\n"
      "  mpirun -np 4 umbra-mpi --threads 1 voxel sim.csv --like dsm.tif --origin auto -o map.bt"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", "umbra-mpi 0.1.0");
  cli::GlobalOptions global;
  cli::add_global_options(app, global);
  cli::add_voxel_command(app, global, &group);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    const int code = group.rank() == 0 ? app.exit(e) : 0;
    MPI_Finalize();
    return code;
  } catch (const CLI::CallForAllHelp& e) {
    const int code = group.rank() == 0 ? app.exit(e) : 0;
    MPI_Finalize();
    return code;
  } catch (const CLI::CallForVersion& e) {
    const int code = group.rank() == 0 ? app.exit(e) : 0;
    MPI_Finalize();
    return code;
  } catch (const CLI::ParseError& e) {
    if (group.rank() == 0)
      std::fprintf(stderr, "umbra-mpi: error: %s (see --help)\n", printable(e.what()).c_str());
    MPI_Finalize();
    return e.get_exit_code();
  } catch (const voxel::RankFailure& e) {
    return abort_job(e.what());
  } catch (const Error& e) {
    return leave(group.rank(), "error", e.what());
  } catch (const std::exception& e) {
    return abort_job(e.what());  // unexpected: it may be one rank's alone
  }
  MPI_Finalize();
  return 0;
}
