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

// Why one channel's figures refuse a fit ("" if they do not): z and yaw integrate, and a free run
// over minutes measures the wander the model does not see (the height's, the heading's), not the
// model, so they are judged restarted every 10 s.
std::string negative_fit(const ChannelFigures& f, const char* axis, const char* on) {
  const bool restarted = f.has_10s;
  const double fit = restarted ? f.fit_10s_pct : f.nrmse_fit_pct;
  if (!(fit < 0.0)) return "";
  std::ostringstream m;
  m.precision(3);
  m << "the " << axis << " fit" << (restarted ? " (restarted every 10 s)" : "") << " on the " << on << " logs is " << fit
    << " %: the model explains less than their mean";
  return m.str();
}
}  // namespace

IdentResult identify(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  opt.validate();
  check_commands_and_clock(logs, opt);
  std::vector<Segment> segs = make_segments(logs, fit_cut(opt));
  // Which axes to fit: those asked for (each must be excited), or those the logs excite.
  const std::array<std::string, 4> problems = excitation_problems(segs, opt);
  std::array<bool, 4> fit_axis{};
  for (std::size_t a = 0; a < 4; ++a) {
    if (opt.axes) {
      fit_axis[a] = (*opt.axes)[a];
      if (fit_axis[a] && !problems[a].empty()) throw InputError(problems[a]);
    } else {
      fit_axis[a] = problems[a].empty();
    }
  }
  if (std::none_of(fit_axis.begin(), fit_axis.end(), [](bool b) { return b; }))
    throw InputError(*std::find_if(problems.begin(), problems.end(), [](const std::string& p) { return !p.empty(); }));
  std::array<bool, 3> fit{};
  for (std::size_t g = 0; g < 3; ++g)
    fit[g] = fit_axis[static_cast<std::size_t>(kGroupAxes[g][0])] || fit_axis[static_cast<std::size_t>(kGroupAxes[g][1])];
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
  static const char* const axis_names[4] = {"vx", "vy", "z", "yaw"};
  static const char* const axis_constants[4] = {"K1, K2", "K3, K4", "K5, K6", "K7, K8"};
  for (std::size_t a = 0; a < 4; ++a) {
    res.identified[a] = fit_axis[a];
    if (fit_axis[a]) continue;
    // Kept, with the uncertainty it came with.
    if (opt.keep.sigma_K)
      for (std::size_t i = 2 * a; i < 2 * a + 2; ++i) res.sigma_K[i] = (*opt.keep.sigma_K)(static_cast<int>(i));
    res.warnings.push_back("not identified: " + std::string(axis_names[a]) + ", whose constants (" + axis_constants[a] +
                           ") and delay are kept from the parameters given (" +
                           (opt.axes ? std::string("not asked for by --axes") : problems[a].substr(7)) + ")");
  }
  std::array<std::vector<std::string>, 4> axis_doubts;  // per axis: why its fit is not a result
  for (Group g : {Group::kHorizontal, Group::kZ, Group::kYaw}) {
    if (!fit[static_cast<std::size_t>(g)]) continue;
    const int gi = static_cast<int>(g);
    const std::array<bool, 2> lanes{fit_axis[static_cast<std::size_t>(kGroupAxes[static_cast<std::size_t>(gi)][0])],
                                    fit_axis[static_cast<std::size_t>(kGroupAxes[static_cast<std::size_t>(gi)][1])]};
    GroupFitter fitter(g, segs, opt, period, n_win, lanes);
    if (fitter.windows() < 3)
      throw InputError("ident: the logs hold fewer than 3 windows of " + std::to_string(opt.window_s) + " s without gaps");
    res.windows = fitter.windows();
    // A lane held (one of the horizontal pair): its constants and delay are the kept model's.
    auto held_k = [&](int i) { return !lanes[static_cast<std::size_t>(g == Group::kHorizontal ? i / 2 : 0)]; };
    std::array<double, 4> k0{};
    for (int i = 0; i < kParams[gi]; ++i)
      k0[static_cast<std::size_t>(i)] = held_k(i) ? opt.keep.K(kFirstK[gi] + i) : opt.k_start(kFirstK[gi] + i);
    std::array<int, 2> held_delay{};
    for (std::size_t lane = 0; lane < 2; ++lane)
      held_delay[lane] = static_cast<int>(std::lround(opt.keep.delay_s(kGroupAxes[static_cast<std::size_t>(gi)][lane]) / period));
    Fit f;
    const std::array<int, 2> delay = search_delays(fitter, g, k0, max_delay, f, lanes, held_delay);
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
      if (held_k(i)) continue;
      const int ki = kFirstK[gi] + i;
      res.model.K(ki) = f.k[static_cast<std::size_t>(i)];
      res.sigma_K[static_cast<std::size_t>(ki)] =
          f.cov_ok ? std::sqrt(std::max(0.0, f.cov[static_cast<std::size_t>(i * np + i)])) : 0.0;
    }
    for (std::size_t lane = 0; lane < (g == Group::kHorizontal ? 2u : 1u); ++lane) {
      if (!lanes[lane]) continue;
      const int axis = kGroupAxes[static_cast<std::size_t>(gi)][lane];
      res.model.delay_s(axis) = delay[lane] * period;
      // The search's upper end is no finding: the best delay may lie beyond it.
      if (delay[lane] == max_delay && max_delay > 0) {
        std::ostringstream m;
        m.precision(3);
        m << "the delay of " << axis_names[axis] << " stopped at --delay-max (" << max_delay * period
          << " s): the best may lie beyond it; fit again with a larger --delay-max";
        axis_doubts[static_cast<std::size_t>(axis)].push_back(m.str());
      }
    }
    // A constant the data did not move, with no covariance to say how well it is known, or one
    // the fit ran into a bound with: not a result.
    for (int i = 0; i < np; ++i) {
      if (held_k(i)) continue;
      const int ki = kFirstK[gi] + i;
      const double k = res.model.K(ki), k0v = opt.k_start(ki);
      std::ostringstream m;
      m.precision(4);
      if (!f.cov_ok && std::abs(k - k0v) <= 1e-6 * std::abs(k0v))
        m << "K" << ki + 1 << " stayed at its start value " << k0v << " and its covariance could not be computed: the data do not determine it";
      else if (k <= kKLower * 1.01 || k >= kKUpper * 0.99)
        m << "K" << ki + 1 << " = " << k << " stopped at the fit's bound [" << kKLower << ", " << kKUpper << "]: the fit ran away";
      if (!m.str().empty()) axis_doubts[static_cast<std::size_t>(ki / 2)].push_back(m.str());
    }
    // Ill-conditioning: large relative uncertainty or a near-perfect correlation.
    if (!f.cov_ok) {
      res.warnings.push_back("covariance of the " + std::string(g == Group::kHorizontal ? "horizontal" : g == Group::kZ ? "z" : "yaw") +
                             " constants could not be computed: the fit is ill-conditioned");
    } else {
      for (int i = 0; i < np; ++i) {
        if (held_k(i)) continue;
        const int ki = kFirstK[gi] + i;
        const double rel = res.sigma_K[static_cast<std::size_t>(ki)] / res.model.K(ki);
        if (rel > 0.1) {
          std::ostringstream m;
          m.precision(2);
          m << "K" << ki + 1 << " is poorly determined (one sigma " << 100 * rel << " % of its value): excite that axis more";
          res.warnings.push_back(m.str());
        }
        for (int j = i + 1; j < np; ++j) {
          if (held_k(j)) continue;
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
  const std::vector<Segment> figure_segs = make_segments(logs, figures_cut(opt));
  res.train = evaluate(figure_segs, res.model);
  // Without --axes, an axis whose fit is no result (a constant at a bound, a fit that explains
  // less than the mean: a closed loop's hold commands, small against the air's disturbance) is
  // skipped as one not excited is, while another axis's fit stands.
  std::array<std::string, 4> why_not;
  for (std::size_t a = 0; a < 4; ++a) {
    if (!res.identified[a]) continue;
    if (!axis_doubts[a].empty()) why_not[a] = axis_doubts[a].front();
    else if (const std::string neg = negative_fit(res.train[a], axis_names[a], "training"); !neg.empty()) why_not[a] = neg;
  }
  std::size_t standing = 0;
  for (std::size_t a = 0; a < 4; ++a) standing += res.identified[a] && why_not[a].empty();
  const bool skip = !opt.axes && standing > 0;
  bool skipped_any = false;
  for (std::size_t a = 0; a < 4; ++a) {
    if (!skip || why_not[a].empty()) {
      res.doubts.insert(res.doubts.end(), axis_doubts[a].begin(), axis_doubts[a].end());
      continue;
    }
    res.identified[a] = false;
    skipped_any = true;
    // Its fit's own warnings go with it.
    const std::string k1 = "K" + std::to_string(2 * a + 1) + " ", k2 = "K" + std::to_string(2 * a + 2) + " ";
    std::erase_if(res.warnings, [&](const std::string& w) { return w.rfind(k1, 0) == 0 || w.rfind(k2, 0) == 0; });
    res.model.K(static_cast<int>(2 * a)) = opt.keep.K(static_cast<int>(2 * a));
    res.model.K(static_cast<int>(2 * a + 1)) = opt.keep.K(static_cast<int>(2 * a + 1));
    res.model.delay_s(static_cast<int>(a)) = opt.keep.delay_s(static_cast<int>(a));
    for (std::size_t i = 2 * a; i < 2 * a + 2; ++i) res.sigma_K[i] = opt.keep.sigma_K ? (*opt.keep.sigma_K)(static_cast<int>(i)) : 0.0;
    res.warnings.push_back("not identified: " + std::string(axis_names[a]) + ", whose constants (" + axis_constants[a] +
                           ") and delay are kept from the parameters given (its fit is no result: " + why_not[a] + ")");
  }
  if (skipped_any) res.train = evaluate(figure_segs, res.model);
  return res;
}

std::vector<std::string> refusal_reasons(const IdentResult& r, const std::optional<Figures>& validation) {
  static const char* names[4] = {"vx", "vy", "z", "yaw"};
  std::vector<std::string> out = r.doubts;
  auto negative = [&](const Figures& f, const char* on) {
    for (std::size_t a = 0; a < 4; ++a)
      if (const std::string m = negative_fit(f[a], names[a], on); !m.empty()) out.push_back(m);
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
