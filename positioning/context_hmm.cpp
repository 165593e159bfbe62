#include "positioning/context_hmm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace umbra::positioning {
namespace {

constexpr double kMinusInfinity = -std::numeric_limits<double>::infinity();
using LogRow = std::array<double, kContextStates>;

double log_of(double p) { return p > 0 ? std::log(p) : kMinusInfinity; }

double log_normal(double z, const Gaussian& g) {
  const double d = z - g.mean;
  return -0.5 * std::log(2 * std::numbers::pi * g.variance) - d * d / (2 * g.variance);
}

double log_sum_exp(const LogRow& v) {
  const double top = *std::max_element(v.begin(), v.end());
  if (top == kMinusInfinity) return kMinusInfinity;
  double sum = 0;
  for (double x : v) sum += std::exp(x - top);
  return top + std::log(sum);
}

}  // namespace

std::array<double, kContextStates> context_log_emission(const ContextModel& model,
                                                        const ContextFeatures& f) {
  LogRow out{};
  for (int s = 0; s < kContextStates; ++s)
    out[s] =
        log_normal(f.num_snr25, model.num_snr25[s]) + log_normal(f.sum_snr25, model.sum_snr25[s]);
  return out;
}

ContextInference infer_context(const ContextModel& model,
                               std::span<const ContextFeatures> sequence) {
  ContextInference out;
  const std::size_t n = sequence.size();
  if (n == 0) return out;
  std::array<LogRow, kContextStates> log_a{};
  LogRow log_pi{};
  for (int i = 0; i < kContextStates; ++i) {
    log_pi[i] = log_of(model.initial[i]);
    for (int j = 0; j < kContextStates; ++j) log_a[i][j] = log_of(model.transition[i][j]);
  }
  std::vector<LogRow> log_e(n);
  for (std::size_t k = 0; k < n; ++k) log_e[k] = context_log_emission(model, sequence[k]);

  // Viterbi: delta[k][j] = best log probability of a path ending in j at k.
  std::vector<LogRow> delta(n);
  std::vector<std::array<int, kContextStates>> from(n);
  for (int j = 0; j < kContextStates; ++j) delta[0][j] = log_pi[j] + log_e[0][j];
  for (std::size_t k = 1; k < n; ++k)
    for (int j = 0; j < kContextStates; ++j) {
      int best = 0;
      double best_score = kMinusInfinity;
      for (int i = 0; i < kContextStates; ++i) {
        const double score = delta[k - 1][i] + log_a[i][j];
        if (score > best_score) best_score = score, best = i;
      }
      delta[k][j] = best_score + log_e[k][j];
      from[k][j] = best;
    }
  out.viterbi.resize(n);
  int state = static_cast<int>(std::max_element(delta[n - 1].begin(), delta[n - 1].end()) -
                               delta[n - 1].begin());
  for (std::size_t k = n; k-- > 0;) {
    out.viterbi[k] = static_cast<ContextState>(state);
    if (k > 0) state = from[k][state];
  }

  // Forward-backward: alpha[k][j] = log P(z_1..z_k, X_k = j), beta[k][i] = log P(z_k+1.. | X_k =
  // i).
  std::vector<LogRow> alpha(n), beta(n);
  for (int j = 0; j < kContextStates; ++j) alpha[0][j] = log_pi[j] + log_e[0][j];
  for (std::size_t k = 1; k < n; ++k)
    for (int j = 0; j < kContextStates; ++j) {
      LogRow terms{};
      for (int i = 0; i < kContextStates; ++i) terms[i] = alpha[k - 1][i] + log_a[i][j];
      alpha[k][j] = log_sum_exp(terms) + log_e[k][j];
    }
  beta[n - 1].fill(0.0);
  for (std::size_t k = n - 1; k-- > 0;)
    for (int i = 0; i < kContextStates; ++i) {
      LogRow terms{};
      for (int j = 0; j < kContextStates; ++j)
        terms[j] = log_a[i][j] + log_e[k + 1][j] + beta[k + 1][j];
      beta[k][i] = log_sum_exp(terms);
    }
  out.log_likelihood = log_sum_exp(alpha[n - 1]);
  out.posterior.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    LogRow joint{};
    for (int s = 0; s < kContextStates; ++s) joint[s] = alpha[k][s] + beta[k][s];
    const double norm = log_sum_exp(joint);
    for (int s = 0; s < kContextStates; ++s) out.posterior[k][s] = std::exp(joint[s] - norm);
  }
  return out;
}

}  // namespace umbra::positioning
