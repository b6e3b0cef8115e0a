// What filter and gain tuning share of NLopt: the algorithm by name, and one minimization run.
#pragma once

#include <nlopt.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace colibri::tuning {

/// The NLopt algorithm called `name`; InputError when unknown or when it needs gradients.
nlopt::algorithm derivative_free_algorithm(const std::string& name);

/// Minimizes f over `opt`'s bounds from x, leaving the best point found in x. Reaching the
/// evaluation limit, a round-off limit or opt.force_stop() all end the run normally.
void minimize(nlopt::opt& opt, std::vector<double>& x, const std::function<double(const std::vector<double>&)>& f);

/// The figures every tuner's `meta` begins with: candidates tried and the objective before and after.
inline std::vector<std::pair<std::string, double>> tuning_figures(int evaluations, double cost_before, double cost_after) {
  return {{"tune_evaluations", evaluations}, {"tune_cost_before", cost_before}, {"tune_cost_after", cost_after}};
}

}  // namespace colibri::tuning
