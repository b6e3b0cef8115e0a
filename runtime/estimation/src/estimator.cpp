// The estimation stage (estimator.hpp).
#include "colibri/estimation/estimator.hpp"

#include "colibri/core/angles.hpp"

namespace colibri::estimation {

namespace {
constexpr double kAttitudeKeep_s = 1.0;   // s of navdata kept for capture-time attitudes
constexpr double kCommandKeep_s = 1.5;    // s of commands kept: more than any input delay
}  // namespace

Estimator::Estimator(const FilterParams& fp, const EstimatorOptions& o, const ModelParams& model)
    : opt_(o), filter_params_(fp), delay_s_(model.delay_s), filter_(fp, o.filter, model), heading_(fp),
      offset_state_(o.heading_bias && fp.heading_offset > 0.0) {}

void Estimator::start(const NavSample& nav, const Vec2& p_start_w) {
  Vec8 x0 = Vec8::Zero();
  x0 << p_start_w(0), p_start_w(1), nav.z, nav.yaw, 0, 0, 0, 0;  // no mark heading yet: navdata's yaw
  x0.segment<2>(kXDot) = rotate_yaw(nav.yaw, Vec2(nav.vx_b, nav.vy_b));
  filter_.reset(nav.t, x0, start_std());
  started_ = true;
}

void Estimator::add_navdata(const NavSample& nav) {
  recent_.push_back(nav);
  while (recent_.size() > 1 && nav.t - recent_.front().t > kAttitudeKeep_s) recent_.pop_front();
  NavSample corrected = nav;
  // With the offset in the filter, its yaw row measures the navdata's yaw as reported.
  if (!offset_state_) corrected.yaw = corrected_yaw(nav.yaw);
  filter_.add_navdata(corrected, sent_.delayed(nav.t, delay_s_));
}

void Estimator::sent(double t, const Vec4& u) {
  sent_.push(t, u);
  sent_.trim(t, kCommandKeep_s);
}

NavSample Estimator::attitude_at(double t_capture) const {
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it)
    if (it->t <= t_capture) return *it;
  return recent_.empty() ? NavSample{} : recent_.back();
}

double Estimator::corrected_yaw(double nav_yaw) const {
  if (offset_state_) return wrap_angle(nav_yaw - filter_.state().x(kYawOffset));
  return opt_.heading_bias ? heading_.corrected(nav_yaw) : nav_yaw;
}

double Estimator::heading_offset() const { return offset_state_ ? filter_.state().x(kYawOffset) : heading_.offset(); }

void Estimator::add_mark_heading(double t_capture, double nav_yaw, double mark_yaw) {
  if (!opt_.heading_bias) return;
  if (!offset_state_) {
    heading_.add(t_capture, nav_yaw, mark_yaw);
    return;
  }
  constexpr double kGateSigma = 3.0;  // as the scalar estimator's
  const FilterParams& f = filter_params_;
  if (!heading_.started()) {
    // The first headings go to the scalar estimator alone: its median start is robust to a
    // flipped pose, and the state starts from it, ungated, at its variance.
    heading_.add(t_capture, nav_yaw, mark_yaw);
    if (heading_.started()) pending_ = {t_capture, {heading_.offset(), heading_.offset_std() * heading_.offset_std(), 0.0}};
    return;
  }
  pending_ = {t_capture, {wrap_angle(nav_yaw - mark_yaw), f.meas_vis_yaw * f.meas_vis_yaw, kGateSigma}};
}

bool Estimator::add_fix(const VisualFix& fix) {
  std::optional<HeadingMeasurement> h;
  if (pending_ && pending_->first == fix.t_capture) h = pending_->second;
  pending_.reset();
  return filter_.add_fix(fix, h);
}

}  // namespace colibri::estimation
