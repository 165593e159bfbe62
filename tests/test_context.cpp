// Context detection (seed 001, Section 5): the HMM's Viterbi path and forward-backward
// posteriors against brute-force enumeration of every state path, the paper's parameters, the
// per-epoch features from an observation table, the JSON model, and `umbra context` end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "core/csv.hpp"
#include "gnss/observation_csv.hpp"
#include "positioning/context_epochs.hpp"
#include "positioning/context_hmm.hpp"
#include "positioning/context_model.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

using positioning::ContextFeatures;
using positioning::ContextModel;
using positioning::ContextState;
using positioning::kContextStates;

double normal_pdf(double z, double mean, double variance) {
  return std::exp(-(z - mean) * (z - mean) / (2 * variance)) /
         std::sqrt(2 * std::numbers::pi * variance);
}

// P(Z_k | S) computed directly from the printed Gaussians (not through the library).
double emission(const ContextModel& m, const ContextFeatures& f, int s) {
  return normal_pdf(f.num_snr25, m.num_snr25[s].mean, m.num_snr25[s].variance) *
         normal_pdf(f.sum_snr25, m.sum_snr25[s].mean, m.sum_snr25[s].variance);
}

// Every one of the 3^n state paths: its joint probability with the features.
struct Enumeration {
  std::vector<int> best_path;
  std::vector<std::array<double, kContextStates>> posterior;
  double total = 0;
};

Enumeration enumerate(const ContextModel& m, const std::vector<ContextFeatures>& z) {
  const std::size_t n = z.size();
  std::size_t paths = 1;
  for (std::size_t k = 0; k < n; ++k) paths *= kContextStates;
  Enumeration out;
  out.posterior.assign(n, {0, 0, 0});
  double best = -1;
  std::vector<int> path(n);
  for (std::size_t code = 0; code < paths; ++code) {
    std::size_t c = code;
    for (std::size_t k = 0; k < n; ++k) path[k] = static_cast<int>(c % 3), c /= 3;
    double p = m.initial[path[0]] * emission(m, z[0], path[0]);
    for (std::size_t k = 1; k < n; ++k)
      p *= m.transition[path[k - 1]][path[k]] * emission(m, z[k], path[k]);
    out.total += p;
    for (std::size_t k = 0; k < n; ++k) out.posterior[k][path[k]] += p;
    if (p > best) best = p, out.best_path = path;
  }
  for (auto& row : out.posterior)
    for (double& v : row) v /= out.total;
  return out;
}

TEST(ContextHmm, PaperParametersAsPrinted) {
  const ContextModel m;
  EXPECT_DOUBLE_EQ(m.transition[0][0], 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.transition[0][2], 0.0);  // indoor never jumps straight to outdoor
  EXPECT_DOUBLE_EQ(m.transition[1][1], 1.0 / 3);
  EXPECT_DOUBLE_EQ(m.initial[1], 0.5);
  EXPECT_DOUBLE_EQ(m.num_snr25[1].variance, 1.36);
  EXPECT_DOUBLE_EQ(m.sum_snr25[2].mean, 350);
  EXPECT_DOUBLE_EQ(m.sum_snr25[2].variance, 5000);
  EXPECT_NO_THROW(positioning::validate(m, "default"));
}

TEST(ContextHmm, SingleEpochPosteriorIsPriorTimesEmission) {
  const ContextModel m;
  const ContextFeatures f{7, 160.0};
  const auto inf = positioning::infer_context(m, std::vector{f});
  double norm = 0;
  std::array<double, 3> expected{};
  for (int s = 0; s < 3; ++s) norm += expected[s] = m.initial[s] * emission(m, f, s);
  for (int s = 0; s < 3; ++s) EXPECT_NEAR(inf.posterior[0][s], expected[s] / norm, 1e-12);
  EXPECT_EQ(inf.viterbi[0], ContextState::intermediate);
  EXPECT_NEAR(inf.log_likelihood, std::log(norm), 1e-9);
}

TEST(ContextHmm, ViterbiAndPosteriorsMatchEnumerationOfEveryPath) {
  const ContextModel m;
  // Deep indoor, then a door (a few strong signals), then open street; and one ambiguous epoch.
  const std::vector<ContextFeatures> z = {{3, 40},  {4, 60},  {5, 90},  {7, 170},
                                          {8, 260}, {9, 330}, {6, 140}, {10, 380}};
  const auto inf = positioning::infer_context(m, z);
  const Enumeration brute = enumerate(m, z);
  ASSERT_EQ(inf.viterbi.size(), z.size());
  for (std::size_t k = 0; k < z.size(); ++k) {
    EXPECT_EQ(static_cast<int>(inf.viterbi[k]), brute.best_path[k]) << "epoch " << k;
    for (int s = 0; s < 3; ++s)
      EXPECT_NEAR(inf.posterior[k][s], brute.posterior[k][s], 1e-9) << "epoch " << k;
  }
  EXPECT_NEAR(inf.log_likelihood, std::log(brute.total), 1e-9);
  EXPECT_EQ(inf.viterbi.front(), ContextState::indoor);
  EXPECT_EQ(inf.viterbi.back(), ContextState::outdoor);
}

TEST(ContextHmm, IndoorToOutdoorPassesThroughIntermediate) {
  // Hand reasoning: A[indoor][outdoor] = 0, so a path from clearly indoor epochs to clearly
  // outdoor ones needs an intermediate epoch between them even with no intermediate evidence.
  const ContextModel m;
  const std::vector<ContextFeatures> z = {{4, 50}, {4, 50}, {9, 350}, {9, 350}};
  const auto inf = positioning::infer_context(m, z);
  const std::vector<ContextState> expected = {ContextState::indoor, ContextState::intermediate,
                                              ContextState::outdoor, ContextState::outdoor};
  EXPECT_EQ(inf.viterbi, expected);
  for (std::size_t k = 0; k < z.size(); ++k)
    EXPECT_NEAR(inf.posterior[k][0] + inf.posterior[k][1] + inf.posterior[k][2], 1.0, 1e-12);
}

TEST(ContextHmm, ModernReceiverFarInTheTailStaysFinite) {
  // 35 signals summing to 1400 dB-Hz: e^-(hundreds) in every state; log space keeps it sane.
  const ContextModel m;
  const std::vector<ContextFeatures> z = {{35, 1400}, {0, 0}, {35, 1400}};
  const auto inf = positioning::infer_context(m, z);
  EXPECT_EQ(inf.viterbi[0], ContextState::outdoor);
  for (const auto& p : inf.posterior)
    for (double v : p) EXPECT_TRUE(std::isfinite(v));
  EXPECT_TRUE(std::isfinite(inf.log_likelihood));
  EXPECT_TRUE(positioning::infer_context(m, std::vector<ContextFeatures>{}).viterbi.empty());
}

gnss::Observation row(double t, const char* sat, double cn0, bool received = true) {
  gnss::Observation o;
  o.time = t;
  o.sat = *gnss::parse_sat_id(sat);
  o.cn0_dbhz = received ? cn0 : NAN;
  o.received = received;
  return o;
}

TEST(ContextEpochs, CountsThresholdReceiversGapsAndSystems) {
  const std::vector<gnss::Observation> table = {
      row(100, "G01", 25.0),     row(100, "G02", 24.9),     row(100, "R03", 40.0),  // receiver a
      row(100, "G01", 30.0),                                                        // receiver b
      row(101, "G01", 31.0),     row(101, "E11", 0, false),                         // a
      row(130, "G05", 28.0),      // a, after a gap
      row(102, "G07", 0, false),  // b: nothing received
  };
  gnss::ReceiverColumn rx{{0, 0, 0, 1, 0, 0, 0, 1}, {"a", "b"}};
  const auto seqs = positioning::context_sequences(table, rx, 25.0, 10.0);
  ASSERT_EQ(seqs.size(), 3u);
  EXPECT_EQ(seqs[0].receiver, "a");
  ASSERT_EQ(seqs[0].epochs.size(), 2u);
  EXPECT_EQ(seqs[0].epochs[0].features.num_snr25, 2);  // 25.0 counts, 24.9 does not
  EXPECT_DOUBLE_EQ(seqs[0].epochs[0].features.sum_snr25, 65.0);
  EXPECT_EQ(seqs[0].epochs[1].features.num_snr25, 1);
  EXPECT_EQ(seqs[1].receiver, "a");  // 29 s later: a new sequence
  EXPECT_DOUBLE_EQ(seqs[1].epochs[0].time, 130);
  EXPECT_EQ(seqs[2].receiver, "b");
  ASSERT_EQ(seqs[2].epochs.size(), 2u);
  EXPECT_EQ(seqs[2].epochs[1].features.num_snr25, 0);  // an epoch of only missing rows counts
  const auto gps_only = positioning::context_sequences(table, rx, 25.0, 10.0, "G");
  EXPECT_EQ(gps_only[0].epochs[0].features.num_snr25, 1);
  const auto one = positioning::context_sequences(table, gnss::ReceiverColumn{}, 25.0, 100.0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].epochs.size(), 4u);  // times 100, 101, 102, 130
  EXPECT_EQ(one[0].epochs[0].features.num_snr25, 3);
}

TEST(ContextModelJson, OverridesAndRefusals) {
  test::TempDir dir;
  std::ofstream(dir / "m.json")
      << R"({"threshold_dbhz": 30, "num_snr25": {"mean": [2, 6, 20]}, "initial": [0.2, 0.3, 0.5]})";
  const ContextModel m = positioning::read_context_model(dir / "m.json");
  EXPECT_DOUBLE_EQ(m.threshold_dbhz, 30);
  EXPECT_DOUBLE_EQ(m.num_snr25[2].mean, 20);
  EXPECT_DOUBLE_EQ(m.num_snr25[2].variance, 4);  // not given: the paper's
  EXPECT_DOUBLE_EQ(m.initial[2], 0.5);
  const auto refused = [&](const std::string& json, const std::string& needle) {
    std::ofstream(dir / "bad.json") << json;
    try {
      positioning::read_context_model(dir / "bad.json");
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << json << " was accepted";
  };
  refused(R"({"transition": [[0.5, 0.5, 0.5], [0.3, 0.3, 0.4], [0, 0.5, 0.5]]})", "sums to");
  refused(R"({"sum_snr25": {"variance": [1, 0, 1]}})", "variances > 0");
  refused(R"({"inital": [0.2, 0.3, 0.5]})", "unknown key 'inital'");
  refused(R"({"initial": [0.5, 0.5]})", "array of 3");
  refused("{\"initial\": ", "not JSON");
}

TEST(CliContext, TableToContextCsvAndPlot) {
  test::TempDir dir;
  // Receiver "in": 60 s of 3 weak-but-counted signals; receiver "out": 60 s of 10 strong ones.
  {
    std::ofstream t(dir / "obs.csv");
    t << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,received,receiver\n";
    for (int s = 0; s < 60; ++s) {
      for (int j = 0; j < 12; ++j)
        t << "1900," << 1000 + s << ",G" << (j + 1 < 10 ? "0" : "") << j + 1 << ",10,40,"
          << (j < 3 ? "27" : "") << ",3000000,1000000,5500000," << (j < 3 ? 1 : 0) << ",in\n";
      for (int j = 0; j < 10; ++j)
        t << "1900," << 1000 + s << ",G" << (j + 1 < 10 ? "0" : "") << j + 1 << ",10,40,36,"
          << "3000000,1000000,5500000,1,out\n";
    }
  }
  const auto r = test::run_umbra("context " + (dir / "obs.csv").string() + " -o " +
                                 (dir / "c.csv").string() + " --plot " + (dir / "c.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "c.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "receiver,gps_week,tow_s,num_snr25,sum_snr25,state,p_indoor,p_intermediate,p_outdoor");
  std::map<std::string, std::map<std::string, int>> states;
  int rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = csv::split_line(line);
    ASSERT_EQ(f.size(), 9u);
    ++states[f[0]][f[5]];
    // By hand: "in" receives 3 signals of 27 dB-Hz (the 9 missing rows add nothing), "out" 10
    // of 36.
    EXPECT_EQ(f[3], f[0] == "out" ? "10" : "3") << line;
    EXPECT_EQ(f[4], f[0] == "out" ? "360.00" : "81.00") << line;
    ++rows;
  }
  EXPECT_EQ(rows, 120);
  EXPECT_EQ(states["in"]["indoor"], 60);
  EXPECT_EQ(states["out"]["outdoor"], 60);
  EXPECT_GT(std::filesystem::file_size(dir / "c.png"), 1000u);

  const auto bad = test::run_umbra("context " + (dir / "obs.csv").string() + " --systems G,X");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("'X' is not a system"), std::string::npos) << bad.err;
  const auto printed = test::run_umbra("context --print-config");
  ASSERT_EQ(printed.exit_code, 0) << printed.err;
  EXPECT_NE(printed.out.find("\"threshold_dbhz\": 25.0"), std::string::npos) << printed.out;
}

TEST(CliContext, RinexReadWithoutOrbits) {
  // The Berlin RINEX 2.11's first epoch (11:10:41.7, 19 satellites), counted by hand from its S1
  // column: 17 at >= 25 dB-Hz (21 and 23 left out) summing to 683; without SBAS S20 (41): 16, 642.
  test::TempDir dir;
  const std::string obs =
      (test::data_dir() / "gnss/smartloc_berlin/Berlin_Potsdamer_Platz.obs").string();
  const auto first_row = [&](const std::string& flags) {
    const auto r = test::run_umbra("context " + obs + " -o " + (dir / "c.csv").string() + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ifstream in(dir / "c.csv");
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    return row;
  };
  EXPECT_EQ(first_row("").substr(0, 32), "1,1900,126641.700,17,683.00,outd");
  EXPECT_EQ(first_row(" --systems G,R").substr(0, 32), "1,1900,126641.700,16,642.00,outd");
}

}  // namespace
}  // namespace umbra
