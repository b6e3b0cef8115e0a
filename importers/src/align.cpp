// Two clocks lined up by the altitude both record (the sonar and motion capture's z).
#include <algorithm>
#include <cmath>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/importers/table.hpp"
#include "bracket.hpp"

namespace colibri::importers {
namespace {

// y(t) by linear interpolation on increasing t; k is a cursor kept between calls of rising t.
double at(const std::vector<double>& ts, const std::vector<double>& ys, double t, std::size_t& k) {
  const Bracket b = bracket(ts, t, k);
  return ys[b.k] + b.w * (ys[b.k + 1] - ys[b.k]);
}

struct Score {
  double r = -2.0;
  std::size_t n = 0;
};

// Pearson correlation of a(t) and b(t - offset) on a grid of step h over their overlap.
Score correlate(const std::vector<double>& ta, const std::vector<double>& ya, const std::vector<double>& tb,
                const std::vector<double>& yb, double offset, double h) {
  const double lo = std::max(ta.front(), tb.front() + offset), hi = std::min(ta.back(), tb.back() + offset);
  Score s;
  if (hi - lo < 1.0) return s;
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  std::size_t ka = 0, kb = 0, n = 0;
  for (double t = lo; t <= hi; t += h, ++n) {
    const double a = at(ta, ya, t, ka), b = at(tb, yb, t - offset, kb);
    sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
  }
  const double m = static_cast<double>(n);
  const double va = saa - sa * sa / m, vb = sbb - sb * sb / m;
  if (va <= 0.0 || vb <= 0.0) return s;
  s.r = (sab - sa * sb / m) / std::sqrt(va * vb);
  s.n = n;
  return s;
}

}  // namespace

Alignment align_altitude(const FlightLog& log, const Mapped& truth, double max_offset_s, double min_correlation) {
  if (log.rows.size() < 2 || truth.t.size() < 2) throw InputError(log.source + ": too few rows to line up two clocks");
  std::vector<double> ta, za;
  for (const LogRow& r : log.rows) ta.push_back(r.t), za.push_back(r.nav.z);
  const std::vector<double>& tb = truth.t;
  const std::vector<double>& zb = *truth.get("gt_z");
  // Coarse at 10 ms over the whole range, then 1 ms around the best.
  Alignment best;
  best.correlation = -2.0;
  auto search = [&](double from, double to, double step) {
    for (double off = from; off <= to + 1e-12; off += step) {
      const Score s = correlate(ta, za, tb, zb, off, 0.01);
      if (s.r > best.correlation) best = Alignment{off, s.r, s.n};
    }
  };
  search(-max_offset_s, max_offset_s, 0.01);
  const double coarse = best.offset_s;
  search(coarse - 0.01, coarse + 0.01, 0.001);
  if (!(best.correlation >= min_correlation))
    throw InputError(log.source + " and " + truth.source + ": the altitudes do not line up within +-" +
                     format_fixed(max_offset_s, 1) + " s: best correlation " + format_fixed(best.correlation, 3) + " at " +
                     format_fixed(best.offset_s, 3) + " s, under " + format_fixed(min_correlation, 2));
  return best;
}

}  // namespace colibri::importers
