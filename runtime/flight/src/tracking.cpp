// The tracking score and the cycle's log row (tracking.hpp).
#include "colibri/flight/tracking.hpp"

#include "colibri/core/angles.hpp"

namespace colibri::flight {

void TrackingScore::add(const Vec4& ref, const TruthState& truth, bool saturated) {
  Vec4 e = ref - truth.s.head<4>();
  e(3) = wrap_angle(e(3));
  sq_ += e.cwiseAbs2();
  max_ = max_.cwiseMax(e.cwiseAbs());
  ++n_;
  if (saturated) ++saturated_;
}

Vec4 TrackingScore::rmse() const { return n_ ? Vec4((sq_ / static_cast<double>(n_)).cwiseSqrt()) : Vec4::Zero(); }

void EstimateScore::add(double t, const estimation::FilterState& s, const TruthState& truth) {
  if (next_t_ && t < *next_t_) return;
  next_t_ = (next_t_ ? *next_t_ : t) + every_s_;
  const estimation::NormalizedError e = estimation::normalized_error(s, truth.s);
  nees_.add(e.nees);
  sum_ += e.per_state;
  ++n_;
}

LogRow log_row(const CycleRecord& c) {
  LogRow row;
  if (c.fix) {
    row.has_vis = true;
    row.vis = *c.fix;
    row.vis_yaw = c.mark_yaw;
  }
  row.t = c.nav.t;
  row.u = c.u;
  row.nav = c.nav;
  row.has_est = true;
  row.est = c.est;
  if (c.ref) {
    row.has_ref = true;
    row.ref = *c.ref;
  }
  if (c.truth) {
    row.has_gt = true;
    row.gt = c.truth->s;
  }
  row.event = c.event;
  if (c.link) {
    row.has_link = true;
    row.seq = c.link->seq;
    row.t_rx = c.link->t_rx;
    row.state = c.link->state;
  }
  return row;
}

}  // namespace colibri::flight
