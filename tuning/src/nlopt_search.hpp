// What filter and gain tuning share of NLopt: the algorithm by name, and one minimization run.
#pragma once

#include <nlopt.hpp>

#include <functional>
#include <string>
#include <vector>

namespace colibri::tuning {

/// The NLopt algorithm called `name`; InputError when unknown or when it needs gradients.
nlopt::algorithm derivative_free_algorithm(const std::string& name);

/// Minimizes f over `opt`'s bounds from x, leaving the best point found in x. Reaching the
/// evaluation limit, a round-off limit or opt.force_stop() all end the run normally.
void minimize(nlopt::opt& opt, std::vector<double>& x, const std::function<double(const std::vector<double>&)>& f);

}  // namespace colibri::tuning
