// NLopt helpers shared by the tuners (nlopt_search.hpp).
#include "nlopt_search.hpp"

#include "colibri/core/error.hpp"

namespace colibri::tuning {

nlopt::algorithm derivative_free_algorithm(const std::string& name) {
  const int a = nlopt_algorithm_from_string(name.c_str());
  if (a < 0)
    throw InputError("--algorithm: unknown NLopt algorithm \"" + name +
                     "\" (for example LN_SBPLX, LN_NELDERMEAD, LN_COBYLA, GN_CRS2_LM, GN_ISRES)");
  // NLopt names say it: the second letter is N for derivative-free, D for gradient-based.
  if (name.size() < 2 || name[1] != 'N')
    throw InputError("--algorithm: " + name + " needs gradients; use a derivative-free one (LN_* or GN_*)");
  return static_cast<nlopt::algorithm>(a);
}

void minimize(nlopt::opt& opt, std::vector<double>& x, const std::function<double(const std::vector<double>&)>& f) {
  using Fn = std::function<double(const std::vector<double>&)>;
  opt.set_min_objective(
      [](unsigned n, const double* v, double*, void* data) { return (*static_cast<const Fn*>(data))(std::vector<double>(v, v + n)); },
      const_cast<Fn*>(&f));
  double best = 0.0;
  try {
    opt.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
    // the best point so far stands
  } catch (const nlopt::forced_stop&) {
  }
}

}  // namespace colibri::tuning
