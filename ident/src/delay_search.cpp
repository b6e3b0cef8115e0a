// The input delays' search for one group (detail.hpp).
#include <algorithm>

#include "detail.hpp"

namespace colibri::ident {

std::array<int, 2> search_delays(GroupFitter& fitter, Group g, const std::array<double, 4>& k0, int max_delay, Fit& f,
                                 std::array<bool, 2> searched, std::array<int, 2> held) {
  // Delay search on a subset of windows (kSearchWindows of them, spread over the logs): a
  // common delay every 8 samples, then a bisection around each axis's best, 4, 2 and 1 samples
  // either side. The horizontal pair shares each trial but each axis keeps the delay where its
  // own share of the cost is least (the axes couple only through the heading).
  const std::size_t stride = std::max<std::size_t>(1, fitter.windows() / kSearchWindows);
  const int axes = g == Group::kHorizontal ? 2 : 1;
  if (axes == 1) searched = {true, false};
  // A lane not searched keeps its delay in every trial.
  auto hold = [&](std::array<int, 2> dd) {
    for (std::size_t a = 0; a < 2; ++a)
      if (!searched[a] && axes == 2) dd[a] = held[a];
    return dd;
  };
  std::array<int, 2> delay = hold({0, 0});
  std::array<double, 2> best{1e300, 1e300};
  std::array<double, 4> k_best = k0;
  double best_total = 1e300;
  // Each trial starts from the constants of the best trial so far.
  auto trial = [&](std::array<int, 2> dd) {
    dd = hold(dd);
    const Fit tf = fitter.solve(dd, k_best, stride, 10, false);
    for (int a = 0; a < axes; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      if (searched[ua] && tf.axis_cost[ua] < best[ua]) best[ua] = tf.axis_cost[ua], delay[ua] = dd[ua];
    }
    if (tf.cost < best_total) best_total = tf.cost, k_best = tf.k;
  };
  // Every delay when there are few to try (logs at 15-30 Hz: a coarse grid there would step by a
  // quarter second), else every 8th and a bisection.
  const bool every = max_delay <= kEveryDelayUpTo;
  for (int d = 0; d <= max_delay; d += every ? 1 : 8) trial({d, d});
  for (int half : {4, 2, 1}) {
    if (every) break;  // every delay was tried: nothing to bisect
    const std::array<int, 2> centre = delay;
    for (int o : {-half, half}) {
      std::array<int, 2> dd{};
      for (std::size_t a = 0; a < 2; ++a) dd[a] = std::clamp(centre[a] + o, 0, max_delay);
      if (axes == 1) dd[1] = dd[0];
      dd = hold(dd);
      if (dd != centre) trial(dd);
    }
  }
  if (axes == 1) delay[1] = delay[0];
  // The subset's choice checked against its neighbours, one sample either side, per axis, on
  // all windows of logs up to three times the search's, on every n-th window of longer ones
  // (still at least three times as many windows as the search saw).
  const std::size_t check_stride = std::max<std::size_t>(1, fitter.windows() / (3 * kSearchWindows));
  f = fitter.solve(delay, k_best, check_stride, 50, false);
  for (int step : {-1, 1}) {
    std::array<bool, 2> active{searched[0], axes == 2 && searched[1]};
    for (;;) {
      std::array<int, 2> dd = delay;
      for (std::size_t a = 0; a < 2; ++a) {
        if (active[a] && (dd[a] + step < 0 || dd[a] + step > max_delay)) active[a] = false;
        if (active[a]) dd[a] += step;
      }
      if (!active[0] && !active[1]) break;
      if (axes == 1) dd[1] = dd[0];
      const Fit t = fitter.solve(dd, f.k, check_stride, 50, false);
      std::array<int, 2> accepted = delay;
      for (std::size_t a = 0; a < static_cast<std::size_t>(axes); ++a) {
        if (!active[a]) continue;
        if (t.axis_cost[a] < f.axis_cost[a]) accepted[a] = dd[a];
        else active[a] = false;
      }
      if (axes == 1) accepted[1] = accepted[0];
      if (accepted == delay) break;
      delay = accepted;
      f = accepted == dd ? t : fitter.solve(delay, t.k, check_stride, 50, false);
    }
  }
  return delay;
}

}  // namespace colibri::ident
