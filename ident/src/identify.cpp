// Output-error identification of model (2)/(3) with multiple shooting, fitted by Ceres with
// automatic differentiation through core/model.hpp's step functions (docs/ident.md): per group,
// the delay search (delay_search.cpp) over the window fitter (window_fitter.cpp), then the fit on
// every window and its covariance.
#include "colibri/ident/identify.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "colibri/core/error.hpp"
#include "detail.hpp"

namespace colibri::ident {

Loss parse_loss(const std::string& name) {
  if (name == "none") return Loss::kNone;
  if (name == "huber") return Loss::kHuber;
  if (name == "cauchy") return Loss::kCauchy;
  throw InputError("--loss: unknown loss \"" + name + "\" (expected none, huber or cauchy)");
}

void IdentOptions::validate() const {
  if (!(window_s >= 0.2 && window_s <= 10.0)) throw InputError("--window: must be in [0.2, 10] s");
  if (!(delay_max_s >= 0.0 && delay_max_s <= 1.0)) throw InputError("--delay-max: must be in [0, 1] s");
  if (!(loss_scale > 0.0)) throw InputError("--loss-scale: must be > 0");
  for (int i = 0; i < 8; ++i)
    if (!(k_start(i) > 0.0 && k_start(i) < 1e3))
      throw InputError("ident: starting value of K" + std::to_string(i + 1) + " must be in (0, 1000)");
}

std::array<bool, 4> parse_axes(const std::string& list) {
  static const char* names[4] = {"vx", "vy", "z", "yaw"};
  std::array<bool, 4> out{};
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    const auto it = std::find(std::begin(names), std::end(names), item);
    if (it == std::end(names)) throw InputError("--axes: unknown axis \"" + item + "\" (expected vx, vy, z, yaw, comma-separated)");
    out[static_cast<std::size_t>(it - std::begin(names))] = true;
  }
  if (std::none_of(out.begin(), out.end(), [](bool b) { return b; })) throw InputError("--axes: name at least one axis");
  return out;
}

namespace {
constexpr std::array<std::array<int, 2>, 3> kGroupAxes = {{{0, 1}, {2, 2}, {3, 3}}};
const char* const kGroupNames[3] = {"vx,vy", "z", "yaw"};
}  // namespace

IdentResult identify(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  opt.validate();
  check_commands_and_clock(logs, opt);
  std::vector<Segment> segs = make_segments(logs, 0.0, opt.gap_factor, 10);
  // Which groups to fit: those asked for (each must be excited), or those the logs excite.
  const std::array<std::string, 4> problems = excitation_problems(segs, opt);
  std::array<bool, 3> fit{};
  std::vector<std::string> skipped;
  for (std::size_t g = 0; g < 3; ++g) {
    const auto [a0, a1] = kGroupAxes[g];
    const std::string& why = !problems[static_cast<std::size_t>(a0)].empty() ? problems[static_cast<std::size_t>(a0)] : problems[static_cast<std::size_t>(a1)];
    if (opt.axes) {
      fit[g] = (*opt.axes)[static_cast<std::size_t>(a0)] || (*opt.axes)[static_cast<std::size_t>(a1)];
      if (fit[g] && !why.empty()) throw InputError(why);
    } else {
      fit[g] = why.empty();
      if (!fit[g]) skipped.push_back(why);
    }
  }
  if (std::none_of(fit.begin(), fit.end(), [](bool b) { return b; })) throw InputError(skipped.front());
  std::vector<double> dts;
  for (const auto& s : segs)
    for (std::size_t i = 1; i < s.t.size(); ++i) dts.push_back(s.t[i] - s.t[i - 1]);
  if (dts.empty()) throw InputError("ident: the logs hold no stretch of navdata long enough to fit");
  const double period = median(dts);
  const std::size_t n_win = std::max<std::size_t>(5, static_cast<std::size_t>(std::lround(opt.window_s / period)));
  const int max_delay = static_cast<int>(std::floor(opt.delay_max_s / period + 1e-9));

  IdentResult res;
  for (const auto& s : segs) {
    res.samples += s.t.size();
    res.segments.push_back({s.source, s.t.front(), s.t.back(), s.t.size()});
  }

  res.model = opt.keep;
  for (std::size_t g = 0; g < 3; ++g)
    if (!fit[g]) {
      for (int a : kGroupAxes[g]) res.identified[static_cast<std::size_t>(a)] = false;
      res.warnings.push_back("not identified: " + std::string(kGroupNames[g]) + ", whose constants and delay are kept from the parameters given (" +
                             (opt.axes ? std::string("not asked for by --axes") : skipped[0].substr(7)) + ")");
      if (!opt.axes) skipped.erase(skipped.begin());
    }
  for (Group g : {Group::kHorizontal, Group::kZ, Group::kYaw}) {
    if (!fit[static_cast<std::size_t>(g)]) continue;
    GroupFitter fitter(g, segs, opt, period, n_win);
    if (fitter.windows() < 3)
      throw InputError("ident: the logs hold fewer than 3 windows of " + std::to_string(opt.window_s) + " s without gaps");
    res.windows = fitter.windows();
    const int gi = static_cast<int>(g);
    std::array<double, 4> k0{};
    for (int i = 0; i < kParams[gi]; ++i) k0[static_cast<std::size_t>(i)] = opt.k_start(kFirstK[gi] + i);
    Fit f;
    const std::array<int, 2> delay = search_delays(fitter, g, k0, max_delay, f);
    // All windows at the chosen delays; with a robust loss, reweighted from that fit (iteratively
    // reweighted least squares, one pass) and fitted again; the covariance from the last fit.
    if (opt.loss == Loss::kNone) {
      f = fitter.solve(delay, f.k, 1, 50, true);
    } else {
      f = fitter.solve(delay, f.k, 1, 50, false);
      fitter.reweight(f, delay);
      f = fitter.solve(delay, f.k, 1, 50, true);
    }
    const int np = kParams[gi];
    for (int i = 0; i < np; ++i) {
      const int ki = kFirstK[gi] + i;
      res.model.K(ki) = f.k[static_cast<std::size_t>(i)];
      res.sigma_K[static_cast<std::size_t>(ki)] =
          f.cov_ok ? std::sqrt(std::max(0.0, f.cov[static_cast<std::size_t>(i * np + i)])) : 0.0;
    }
    if (g == Group::kHorizontal) {
      res.model.delay_s(0) = delay[0] * period;
      res.model.delay_s(1) = delay[1] * period;
    } else {
      res.model.delay_s(g == Group::kZ ? 2 : 3) = delay[0] * period;
    }
    // A constant the data did not move, with no covariance to say how well it is known, or one
    // the fit ran into a bound with: not a result.
    for (int i = 0; i < np; ++i) {
      const int ki = kFirstK[gi] + i;
      const double k = res.model.K(ki), k0v = opt.k_start(ki);
      std::ostringstream m;
      m.precision(4);
      if (!f.cov_ok && std::abs(k - k0v) <= 1e-6 * std::abs(k0v))
        m << "K" << ki + 1 << " stayed at its start value " << k0v << " and its covariance could not be computed: the data do not determine it";
      else if (k <= kKLower * 1.01 || k >= kKUpper * 0.99)
        m << "K" << ki + 1 << " = " << k << " stopped at the fit's bound [" << kKLower << ", " << kKUpper << "]: the fit ran away";
      if (!m.str().empty()) res.doubts.push_back(m.str());
    }
    // Ill-conditioning: large relative uncertainty or a near-perfect correlation.
    if (!f.cov_ok) {
      res.warnings.push_back("covariance of the " + std::string(g == Group::kHorizontal ? "horizontal" : g == Group::kZ ? "z" : "yaw") +
                             " constants could not be computed: the fit is ill-conditioned");
    } else {
      for (int i = 0; i < np; ++i) {
        const int ki = kFirstK[gi] + i;
        const double rel = res.sigma_K[static_cast<std::size_t>(ki)] / res.model.K(ki);
        if (rel > 0.1) {
          std::ostringstream m;
          m.precision(2);
          m << "K" << ki + 1 << " is poorly determined (one sigma " << 100 * rel << " % of its value): excite that axis more";
          res.warnings.push_back(m.str());
        }
        for (int j = i + 1; j < np; ++j) {
          const double cij = f.cov[static_cast<std::size_t>(i * np + j)];
          const double rho = cij / std::sqrt(f.cov[static_cast<std::size_t>(i * np + i)] * f.cov[static_cast<std::size_t>(j * np + j)]);
          if (std::abs(rho) > 0.995) {
            std::ostringstream m;
            m.precision(4);
            m << "K" << ki + 1 << " and K" << kFirstK[gi] + j + 1 << " are correlated at " << rho
              << ": the fit cannot tell them apart";
            res.warnings.push_back(m.str());
          }
        }
      }
    }
  }
  res.train = evaluate(make_segments(logs, opt.eval_gap_s, 0.0, 10), res.model);
  return res;
}

std::vector<std::string> refusal_reasons(const IdentResult& r, const std::optional<Figures>& validation) {
  static const char* names[4] = {"vx", "vy", "z", "yaw"};
  std::vector<std::string> out = r.doubts;
  // z and yaw integrate: a free run over minutes measures the wander the model does not see (the
  // height's, the heading's), not the model, so they are judged restarted every 10 s.
  auto negative = [&](const Figures& f, const char* on) {
    for (std::size_t a = 0; a < 4; ++a) {
      const bool restarted = f[a].has_10s;
      const double fit = restarted ? f[a].fit_10s_pct : f[a].nrmse_fit_pct;
      if (fit < 0.0) {
        std::ostringstream m;
        m.precision(3);
        m << "the " << names[a] << " fit" << (restarted ? " (restarted every 10 s)" : "") << " on the " << on << " logs is "
          << fit << " %: the model explains less than their mean";
        out.push_back(m.str());
      }
    }
  };
  auto negative_fitted = [&](const Figures& f, const char* on) {
    Figures only = f;
    for (std::size_t a = 0; a < 4; ++a)
      if (!r.identified[a]) only[a].nrmse_fit_pct = only[a].fit_10s_pct = 0.0;  // kept, not fitted: not this fit's to answer for
    negative(only, on);
  };
  negative_fitted(r.train, "training");
  if (validation) negative_fitted(*validation, "validation");
  return out;
}

}  // namespace colibri::ident
