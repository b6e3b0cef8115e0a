// Output-error identification of model (2)/(3) with multiple shooting, fitted by Ceres with
// automatic differentiation through core/model.hpp's step functions (docs/ident.md): per group,
// the delay search (delay_search.cpp) over the window fitter (window_fitter.cpp), then the fit on
// every window and its covariance.
#include "colibri/ident/identify.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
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
  if (!(noise_window_s >= 0.2 && noise_window_s <= 20.0)) throw InputError("--noise-window: must be in [0.2, 20] s");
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

namespace {

const char* const kAxisNames[4] = {"vx", "vy", "z", "yaw"};
const char* const kAxisConstants[4] = {"K1, K2", "K3, K4", "K5, K6", "K7, K8"};

// Which axes to fit: those asked for (each must be excited), or those the logs excite.
std::array<bool, 4> axes_to_fit(const std::array<std::string, 4>& problems, const IdentOptions& opt) {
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
  return fit_axis;
}

// An axis left as the options keep it, with the uncertainty it came with, and the warning why.
void keep_axis(std::size_t a, const IdentOptions& opt, const std::string& why, IdentResult& res) {
  res.identified[a] = false;
  res.model.K(static_cast<int>(2 * a)) = opt.keep.K(static_cast<int>(2 * a));
  res.model.K(static_cast<int>(2 * a + 1)) = opt.keep.K(static_cast<int>(2 * a + 1));
  res.model.delay_s(static_cast<int>(a)) = opt.keep.delay_s(static_cast<int>(a));
  for (std::size_t i = 2 * a; i < 2 * a + 2; ++i) res.sigma_K[i] = opt.keep.sigma_K ? (*opt.keep.sigma_K)(static_cast<int>(i)) : 0.0;
  res.warnings.push_back("not identified: " + std::string(kAxisNames[a]) + ", whose constants (" + kAxisConstants[a] +
                         ") and delay are kept from the parameters given (" + why + ")");
}

// What the logs' sampling sets for every group.
struct Grid {
  double period = 0.0;    // s, the median step
  int max_delay = 0;      // samples
};

// Ill-conditioning: large relative uncertainty or a near-perfect correlation, one warning each.
void conditioning_warnings(Group g, const Fit& f, const std::function<bool(int)>& held_k, IdentResult& res) {
  const int gi = static_cast<int>(g), np = kParams[gi];
  if (!f.cov_ok) {
    res.warnings.push_back("covariance of the " + std::string(g == Group::kHorizontal ? "horizontal" : g == Group::kZ ? "z" : "yaw") +
                           " constants could not be computed: the fit is ill-conditioned");
    return;
  }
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
        m << "K" << ki + 1 << " and K" << kFirstK[gi] + j + 1 << " are correlated at " << rho << ": the fit cannot tell them apart";
        res.warnings.push_back(m.str());
      }
    }
  }
}

// One group's fit: its delays searched, its constants fitted on every window with the robust
// loss's reweighting, written into res; why an axis's result is none goes into axis_doubts.
void fit_group(Group g, const std::vector<Segment>& segs, const IdentOptions& opt, const Grid& grid, const std::array<bool, 2>& lanes,
               IdentResult& res, std::array<std::vector<std::string>, 4>& axis_doubts) {
  const int gi = static_cast<int>(g);
  // z and yaw by prediction error take their own windows: the noise model's filter restarts in each.
  const bool noise_model = noise_modelled(g, opt);
  const double window_s = noise_model ? opt.noise_window_s : opt.window_s;
  const std::size_t n_win = std::max<std::size_t>(5, static_cast<std::size_t>(std::lround(window_s / grid.period)));
  GroupFitter fitter(g, segs, opt, grid.period, n_win, lanes);
  if (fitter.windows() < 3)
    throw InputError("ident: the logs hold fewer than 3 windows of " + std::to_string(window_s) + " s without gaps");
  (noise_model ? res.noise_windows : res.windows) = fitter.windows();
  // A lane held (one of the horizontal pair): its constants and delay are the kept model's.
  const std::function<bool(int)> held_k = [&](int i) { return !lanes[static_cast<std::size_t>(g == Group::kHorizontal ? i / 2 : 0)]; };
  std::array<double, 4> k0{};
  for (int i = 0; i < kParams[gi]; ++i)
    k0[static_cast<std::size_t>(i)] = held_k(i) ? opt.keep.K(kFirstK[gi] + i) : opt.k_start(kFirstK[gi] + i);
  std::array<int, 2> held_delay{};
  for (std::size_t lane = 0; lane < 2; ++lane)
    held_delay[lane] = static_cast<int>(std::lround(opt.keep.delay_s(kGroupAxes[static_cast<std::size_t>(gi)][lane]) / grid.period));
  Fit f;
  const std::array<int, 2> delay = search_delays(fitter, g, k0, grid.max_delay, f, lanes, held_delay);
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
    res.sigma_K[static_cast<std::size_t>(ki)] = f.cov_ok ? std::sqrt(std::max(0.0, f.cov[static_cast<std::size_t>(i * np + i)])) : 0.0;
  }
  for (std::size_t lane = 0; lane < (g == Group::kHorizontal ? 2u : 1u); ++lane) {
    if (!lanes[lane]) continue;
    const int axis = kGroupAxes[static_cast<std::size_t>(gi)][lane];
    res.model.delay_s(axis) = delay[lane] * grid.period;
    // The search's upper end is no finding: the best delay may lie beyond it.
    if (delay[lane] == grid.max_delay && grid.max_delay > 0) {
      std::ostringstream m;
      m.precision(3);
      m << "the delay of " << kAxisNames[axis] << " stopped at --delay-max (" << grid.max_delay * grid.period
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
    // A flexible noise model can take a short or sparse excitation's response for noise (a 12 s
    // pulse run: K6 one sigma 49 %, a 0.5 s delay; a good flight's is under 5 %): then no finding.
    else if (noise_model && f.cov_ok && res.sigma_K[static_cast<std::size_t>(ki)] > 0.15 * k)
      m << "K" << ki + 1 << "'s one sigma is " << std::lround(100.0 * res.sigma_K[static_cast<std::size_t>(ki)] / k)
        << " % of its value by prediction error (--disturbance): its noise model took the commands' response for noise; "
           "fit without --disturbance, or from a longer excitation flight";
    if (!m.str().empty()) axis_doubts[static_cast<std::size_t>(ki / 2)].push_back(m.str());
  }
  conditioning_warnings(g, f, held_k, res);
}

// Without --axes, an axis whose fit is no result (a constant at a bound, a fit that explains less
// than the mean: a closed loop's hold commands, small against the air's disturbance) is skipped as
// one not excited is, while another axis's fit stands; otherwise its doubts refuse the fit.
// Whether any was skipped.
bool skip_failed_axes(const IdentOptions& opt, const std::array<std::vector<std::string>, 4>& axis_doubts, IdentResult& res) {
  std::array<std::string, 4> why_not;
  for (std::size_t a = 0; a < 4; ++a) {
    if (!res.identified[a]) continue;
    if (!axis_doubts[a].empty()) why_not[a] = axis_doubts[a].front();
    else if (const std::string neg = negative_fit(res.train[a], kAxisNames[a], "training"); !neg.empty()) why_not[a] = neg;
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
    skipped_any = true;
    // Its fit's own warnings go with it.
    auto constant = [](std::size_t k) {
      std::ostringstream m;
      m << 'K' << k << ' ';
      return m.str();
    };
    const std::string k1 = constant(2 * a + 1), k2 = constant(2 * a + 2);
    std::erase_if(res.warnings, [&](const std::string& w) { return w.rfind(k1, 0) == 0 || w.rfind(k2, 0) == 0; });
    std::string why = "its fit is no result: ";
    why += why_not[a];
    keep_axis(a, opt, why, res);
  }
  return skipped_any;
}

}  // namespace

IdentResult identify(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  opt.validate();
  check_commands_and_clock(logs, opt);
  std::vector<Segment> segs = make_segments(logs, fit_cut(opt));
  const std::array<std::string, 4> problems = excitation_problems(segs, opt);
  const std::array<bool, 4> fit_axis = axes_to_fit(problems, opt);
  std::vector<double> dts;
  for (const auto& s : segs)
    for (std::size_t i = 1; i < s.t.size(); ++i) dts.push_back(s.t[i] - s.t[i - 1]);
  if (dts.empty()) throw InputError("ident: the logs hold no stretch of navdata long enough to fit");
  Grid grid;
  grid.period = median(dts);
  grid.max_delay = static_cast<int>(std::floor(opt.delay_max_s / grid.period + 1e-9));

  IdentResult res;
  for (const auto& s : segs) {
    res.samples += s.t.size();
    res.segments.push_back({s.source, s.t.front(), s.t.back(), s.t.size()});
  }
  res.model = opt.keep;
  for (std::size_t a = 0; a < 4; ++a)
    if (!fit_axis[a]) keep_axis(a, opt, opt.axes ? std::string("not asked for by --axes") : problems[a].substr(7), res);
  std::array<std::vector<std::string>, 4> axis_doubts;  // per axis: why its fit is not a result
  std::vector<Segment> noise_segs;                      // z and yaw by prediction error: noise_cut's
  for (Group g : {Group::kHorizontal, Group::kZ, Group::kYaw}) {
    const auto& ga = kGroupAxes[static_cast<std::size_t>(g)];
    const std::array<bool, 2> lanes{fit_axis[static_cast<std::size_t>(ga[0])], fit_axis[static_cast<std::size_t>(ga[1])]};
    if (!(lanes[0] || lanes[1])) continue;
    if (noise_modelled(g, opt)) {
      if (noise_segs.empty()) noise_segs = make_segments(logs, noise_cut(opt));
      fit_group(g, noise_segs, opt, grid, lanes, res, axis_doubts);
    } else {
      fit_group(g, segs, opt, grid, lanes, res, axis_doubts);
    }
  }
  const std::vector<Segment> figure_segs = make_segments(logs, figures_cut(opt));
  res.train = evaluate(figure_segs, res.model);
  if (skip_failed_axes(opt, axis_doubts, res)) res.train = evaluate(figure_segs, res.model);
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
