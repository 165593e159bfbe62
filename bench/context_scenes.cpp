// Indoor / intermediate / outdoor sequences for the context-detection evaluation
// (docs/context.md), made from an outdoor simulation (`umbra simulate`, static street
// receivers): each receiver's epochs are cut into scenes of --scene seconds cycling outdoor ->
// intermediate -> indoor -> intermediate -> outdoor ... (a walk into a building and out again;
// the HMM never jumps indoor <-> outdoor either). Outdoor keeps the simulated signals.
// Intermediate (a portico: roof overhead, one wall) loses every signal from the half of the sky
// behind the wall and above 60 degrees through a building entry loss; indoor loses all of them.
// The loss per signal and epoch is N(--loss, --loss-sigma) dB (ITU-R P.2109's median entry loss
// of a traditional building at 1.5 GHz is about 15-20 dB); a signal left under --floor dB-Hz is
// not tracked (a missing row). Writes the table (with a receiver column) and the truth per epoch.
//   context_scenes SIM.csv -o scenes.csv --truth truth.csv [--scene 60] [--loss 20] [--seed 1]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/counter_rng.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Indoor/intermediate/outdoor scenes from an outdoor simulation"};
  std::string sim, output, truth_path;
  double scene_s = 60, loss_db = 20, loss_sigma_db = 5, floor_dbhz = 15;
  std::uint64_t seed = 1;
  app.add_option("sim", sim)->required();
  app.add_option("-o", output)->required();
  app.add_option("--truth", truth_path)->required();
  app.add_option("--scene", scene_s);
  app.add_option("--loss", loss_db);
  app.add_option("--loss-sigma", loss_sigma_db);
  app.add_option("--floor", floor_dbhz);
  app.add_option("--seed", seed);
  CLI11_PARSE(app, argc, argv);
  try {
    std::ifstream in(sim);
    std::string line;
    if (!std::getline(in, line)) umbra::fail("{}: empty", sim);
    const auto header = umbra::csv::split_line(line);
    std::map<std::string, std::size_t> col;
    for (std::size_t k = 0; k < header.size(); ++k) col[header[k]] = k;
    for (const char* c : {"tow_s", "az_deg", "el_deg", "cn0_dbhz", "receiver"})
      if (!col.count(c)) umbra::fail("{}: no {} column", sim, c);
    std::ofstream out(output), truth(truth_path);
    out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,received,receiver\n";
    truth << "receiver,tow_s,truth\n";
    const char* names[] = {"outdoor", "intermediate", "indoor", "intermediate"};
    const umbra::CounterRng rng(seed);
    std::map<std::string, double> start;  // first epoch per receiver
    std::map<std::string, std::uint64_t> receiver_no;
    std::map<std::pair<std::string, std::string>, bool> written;
    std::uint64_t row = 0;
    while (std::getline(in, line)) {
      auto f = umbra::csv::split_line(line);
      const std::string& rx = f[col["receiver"]];
      const double tow = std::stod(f[col["tow_s"]]);
      if (!start.count(rx)) start[rx] = tow, receiver_no[rx] = receiver_no.size();
      const auto scene = static_cast<std::size_t>(std::floor((tow - start[rx]) / scene_s)) % 4;
      // The portico's wall faces a direction of its own per receiver and scene.
      const double wall_az =
          360 *
          rng.uniform(1, receiver_no[rx], static_cast<std::uint64_t>((tow - start[rx]) / scene_s));
      const double az = std::stod(f[col["az_deg"]]), el = std::stod(f[col["el_deg"]]);
      double d = std::fmod(std::abs(az - wall_az), 360.0);
      d = std::min(d, 360 - d);
      const bool covered = scene == 2 || (scene % 2 == 1 && (d < 90 || el > 60));
      // The simulator writes no received column: a missing signal has no C/N0.
      bool received =
          col.count("received") ? f[col["received"]] == "1" : !f[col["cn0_dbhz"]].empty();
      std::string cn0 = f[col["cn0_dbhz"]];
      if (covered && received && !cn0.empty()) {
        const double v = std::stod(cn0) - (loss_db + loss_sigma_db * rng.normal(2, row));
        received = v >= floor_dbhz;
        cn0 = received ? fmt::format("{:.2f}", v) : "";
      }
      ++row;
      out << fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", f[col["gps_week"]], f[col["tow_s"]],
                         f[col["sat"]], f[col["az_deg"]], f[col["el_deg"]], cn0, f[col["rx_x"]],
                         f[col["rx_y"]], f[col["rx_z"]], received ? 1 : 0, rx);
      if (!written[{rx, f[col["tow_s"]]}]) {
        written[{rx, f[col["tow_s"]]}] = true;
        truth << fmt::format("{},{},{}\n", rx, f[col["tow_s"]], names[scene]);
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "context_scenes: {}\n", e.what());
    return 1;
  }
  return 0;
}
