#include "cli/commands.hpp"
namespace umbra::cli {
void add_bench_command(CLI::App&, const GlobalOptions&) {}
}
