// The `linear` and `ardrone` plants and the exact per-axis delay line.
#include "colibri/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/model.hpp"

namespace colibri::sim {

DelayLine::DelayLine(const Vec4& delay_s, double dt) {
  int longest = 0;
  for (int i = 0; i < 4; ++i) {
    const double steps = delay_s(i) / dt;
    int n = static_cast<int>(std::floor(steps));
    double f = steps - n;
    // Delays meant as whole steps come out of the division a rounding error away from them.
    if (f < 1e-9) f = 0.0;
    if (f > 1.0 - 1e-9) {
      f = 0.0;
      ++n;
    }
    whole_[static_cast<std::size_t>(i)] = n;
    frac_[static_cast<std::size_t>(i)] = f;
    longest = std::max(longest, n + 1);
  }
  ring_.assign(static_cast<std::size_t>(longest + 1), Vec4::Zero());
}

void DelayLine::push(const Vec4& u) {
  head_ = (head_ + 1) % ring_.size();
  ring_[head_] = u;
  count_ = std::min(count_ + 1, ring_.size());
}

double DelayLine::command_steps_ago(int axis, int n) const {
  if (static_cast<std::size_t>(n) >= count_) return 0.0;
  const std::size_t idx = (head_ + ring_.size() - static_cast<std::size_t>(n)) % ring_.size();
  return ring_[idx](axis);
}

int DelayLine::pieces(std::array<double, 5>& frac, std::array<Vec4, 5>& u) const {
  // Break points of the step (fractions in (0, 1)) where some axis's delayed command changes.
  std::array<double, 6> cuts{};
  int nc = 0;
  cuts[static_cast<std::size_t>(nc++)] = 0.0;
  for (double f : frac_)
    if (f > 0.0) cuts[static_cast<std::size_t>(nc++)] = f;
  cuts[static_cast<std::size_t>(nc++)] = 1.0;
  // Insertion sort of at most six values (std::sort on a partial std::array trips GCC 12's
  // -Warray-bounds).
  for (int i = 1; i < nc; ++i)
    for (int j = i; j > 0 && cuts[static_cast<std::size_t>(j)] < cuts[static_cast<std::size_t>(j - 1)]; --j)
      std::swap(cuts[static_cast<std::size_t>(j)], cuts[static_cast<std::size_t>(j - 1)]);
  int n = 0;
  for (int c = 0; c + 1 < nc; ++c) {
    const double a = cuts[static_cast<std::size_t>(c)], b = cuts[static_cast<std::size_t>(c + 1)];
    if (b - a <= 0.0) continue;
    const double mid = 0.5 * (a + b);
    Vec4 cmd;
    for (int i = 0; i < 4; ++i) {
      const std::size_t si = static_cast<std::size_t>(i);
      // Within the step, before the axis's fraction the command one step older is in force.
      const int ago = whole_[si] + (mid < frac_[si] ? 1 : 0);
      cmd(i) = command_steps_ago(i, ago);
    }
    frac[static_cast<std::size_t>(n)] = b - a;
    u[static_cast<std::size_t>(n)] = cmd;
    ++n;
  }
  return n;
}

FlagDelay::FlagDelay(double delay_s, double dt)
    : ring_(static_cast<std::size_t>(std::max(0L, std::lround(delay_s / dt))) + 1, false) {}

bool FlagDelay::push(bool on) {
  ring_[head_] = on;  // the oldest slot takes the newest flag
  head_ = (head_ + 1) % ring_.size();
  return ring_[head_];
}

HoverHold::HoverHold(const ArdronePlantParams& a, double delay_s, double dt)
    : kv_(a.hover_velocity_gain), kp_(a.hover_position_gain), fix_speed_(a.hover_fix_speed), flag_(delay_s, dt) {}

Vec2 HoverHold::estimate_w(double psi, const Vec2& v_w) const { return v_w + rotate_yaw<double>(psi, bias_b_); }

bool HoverHold::begin(const Hover& h, double psi, const Vec2& v_w) {
  const bool on = flag_.push(h.on);
  bias_b_ = h.velocity_bias_b;
  if (!on) fixed_ = false;
  on_ = on;
  if (on_ && !fixed_ && estimate_w(psi, v_w).norm() < fix_speed_) {
    fixed_ = true;
    offset_w_.setZero();
  }
  return on_;
}

Vec2 HoverHold::acceleration(double psi, const Vec2& v_w) const {
  const Vec2 a = -kv_ * estimate_w(psi, v_w);
  return fixed_ ? Vec2(a - kp_ * offset_w_) : a;
}

void HoverHold::end(double psi, const Vec2& v_w, double dt) {
  if (fixed_) offset_w_ += estimate_w(psi, v_w) * dt;
}

PlantKind parse_plant(const std::string& name) {
  if (name == "linear") return PlantKind::kLinear;
  if (name == "ardrone") return PlantKind::kArdrone;
  throw InputError("--plant: unknown plant \"" + name + "\" (expected linear or ardrone)");
}

const char* plant_name(PlantKind k) { return k == PlantKind::kLinear ? "linear" : "ardrone"; }

namespace {

class LinearPlant final : public Plant {
 public:
  LinearPlant(const ModelParams& m, double dt, const ArdronePlantParams& hover)
      : k_(m.K), delay_s_(m.delay_s), dt_(dt), hover_params_(hover), delay_(m.delay_s, dt), hold_(hover, m.delay_s(0), dt) {}
  void reset(const TruthState& s) override {
    s_ = s.s;
    delay_ = DelayLine(delay_s_, dt_);
    hold_ = HoverHold(hover_params_, delay_s_(0), dt_);
  }
  void step(const Vec4& u, const Hover& hover, const Vec2& wind_w, const LoopRates& /*loop*/) override {
    delay_.push(u);
    std::array<double, 5> frac{};
    std::array<Vec4, 5> cmd{};
    const int n = delay_.pieces(frac, cmd);
    const Vec2 v_w = s_.segment<2>(kXDot);
    const bool held = hold_.begin(hover, s_(kPsi), v_w);
    if (held) {
      // The hold's acceleration in command units, at the step's start.
      const Vec2 a_b = rotate_yaw<double>(-s_(kPsi), hold_.acceleration(s_(kPsi), v_w));
      const Vec2 u_xy(a_b(0) / k_(0), a_b(1) / k_(2));
      for (int i = 0; i < n; ++i) {
        Vec4& c = cmd[static_cast<std::size_t>(i)];
        c.head<2>() = u_xy.cwiseMax(-1.0).cwiseMin(1.0);
        c(3) = 0.0;
      }
    }
    for (int i = 0; i < n; ++i)
      s_ = model_step<double>(s_, cmd[static_cast<std::size_t>(i)], k_, frac[static_cast<std::size_t>(i)] * dt_, wind_w);
    if (held) hold_.end(s_(kPsi), s_.segment<2>(kXDot), dt_);
    s_(kPsi) = wrap_angle(s_(kPsi));
  }
  void push(const Vec3& dv_w) override { s_.segment<3>(kXDot) += dv_w; }
  TruthState truth() const override { return TruthState{s_, 0.0, 0.0}; }
  Vec4 authority() const override { return Vec4(k_(0), k_(2), k_(4), k_(6)); }

 private:
  ModelGains<double> k_;
  Vec4 delay_s_;
  double dt_;
  ArdronePlantParams hover_params_;
  DelayLine delay_;
  HoverHold hold_;
  Vec8 s_ = Vec8::Zero();
};

// State of the ardrone plant: position (3), yaw, world velocity (3), yaw rate, pitch and its rate,
// roll and its rate.
using State12 = Eigen::Matrix<double, 12, 1>;
enum : int { kTheta = 8, kThetaDot = 9, kPhi = 10, kPhiDot = 11 };

class ArdronePlant final : public Plant {
  static Vec4 delays(const ArdronePlantParams& a) {
    return Vec4(a.command_delay, a.command_delay, a.command_delay + a.vertical_delay, a.command_delay);
  }

 public:
  ArdronePlant(const ArdronePlantParams& a, double dt)
      : a_(a), dt_(dt), delay_(delays(a), dt), hold_(a, a.command_delay, dt) {}
  void reset(const TruthState& s) override {
    x_.setZero();
    x_.head<8>() = s.s;
    x_(kTheta) = s.pitch;
    x_(kPhi) = s.roll;
    delay_ = DelayLine(delays(a_), dt_);
    hold_ = HoverHold(a_, a_.command_delay, dt_);
  }
  void step(const Vec4& u, const Hover& hover, const Vec2& wind_w, const LoopRates& loop) override {
    delay_.push(u.cwiseMax(-1.0).cwiseMin(1.0));
    std::array<double, 5> frac{};
    std::array<Vec4, 5> cmd{};
    const int n = delay_.pieces(frac, cmd);
    const bool held = hold_.begin(hover, x_(kPsi), x_.segment<2>(kXDot));
    for (int i = 0; i < n; ++i) {
      const Vec4& c = cmd[static_cast<std::size_t>(i)];
      x_ = rk4_step<double>([&](const State12& x) { return derivative(x, c, held, wind_w, loop); }, x_,
                            frac[static_cast<std::size_t>(i)] * dt_);
    }
    if (held) hold_.end(x_(kPsi), x_.segment<2>(kXDot), dt_);
    x_(kPsi) = wrap_angle(x_(kPsi));
    if (x_(kZ) < 0.0) {  // the ground
      x_(kZ) = 0.0;
      x_(kZDot) = std::max(0.0, x_(kZDot));
    }
  }
  void push(const Vec3& dv_w) override { x_.segment<3>(kXDot) += dv_w; }
  TruthState truth() const override { return TruthState{x_.head<8>(), x_(kPhi), x_(kTheta)}; }
  Vec4 authority() const override {
    const double g = 9.81;
    return Vec4(g * std::tan(a_.euler_angle_max), g * std::tan(a_.euler_angle_max * a_.lateral_tilt_ratio),
                a_.control_vz_max / a_.vz_time_constant, a_.control_yaw / a_.yaw_rate_time_constant);
  }

 private:
  // held: the firmware's hover flies the tilt instead of u.
  State12 derivative(const State12& x, const Vec4& u, bool held, const Vec2& wind_w, const LoopRates& loop) const {
    constexpr double g = 9.81;  // m/s^2
    // Firmware set-points from the normalized command (docs/conventions.md for the signs).
    const double pitch_max = a_.euler_angle_max, roll_max = a_.euler_angle_max * a_.lateral_tilt_ratio;
    double theta_sp = u(0) * pitch_max;   // nose down: accelerate forward
    double phi_sp = -u(1) * roll_max;     // right side down: accelerate right
    double r_sp = u(3) * a_.control_yaw;
    if (held) {
      // The tilt that gives the hold's acceleration, within the tilt limit.
      const Vec2 a_b = rotate_yaw<double>(-x(kPsi), hold_.acceleration(x(kPsi), x.segment<2>(kXDot)));
      theta_sp = std::clamp(std::atan(a_b(0) / g), -pitch_max, pitch_max);
      phi_sp = std::clamp(-std::atan(a_b(1) / g), -roll_max, roll_max);
      r_sp = 0.0;
    }
    double vz_sp = u(2) * a_.control_vz_max;
    if (x(kZ) >= a_.altitude_max && vz_sp > 0.0) vz_sp = 0.0;
    vz_sp += loop.vz;
    r_sp += loop.yaw_rate;
    const double wn = a_.attitude_frequency, zeta = a_.attitude_damping;
    State12 d;
    d.segment<3>(0) = x.segment<3>(kXDot);
    d(kPsi) = x(kPsiDot);
    // Thrust tilted by pitch and roll with the vertical loop holding the weight:
    // a_h = g [tan(theta), -tan(phi) / cos(theta)] in the heading frame.
    const double th = x(kTheta), ph = x(kPhi);
    const Vec2 a_head(g * std::tan(th), -g * std::tan(ph) / std::cos(th));
    const Vec2 a_thrust = rotate_yaw<double>(x(kPsi), a_head);
    // Drag on the air-relative velocity, in the body frame: y_b takes lateral_drag_ratio times x_b's.
    const Vec2 v_air = x.segment<2>(kXDot) - wind_w;
    const Vec2 v_air_b = rotate_yaw<double>(-x(kPsi), v_air);
    const Vec2 drag_b = -(a_.drag_linear + a_.drag_quadratic * v_air.norm()) * Vec2(v_air_b(0), a_.lateral_drag_ratio * v_air_b(1));
    const Vec2 a_drag = rotate_yaw<double>(x(kPsi), drag_b);
    d.segment<2>(kXDot) = a_thrust + a_drag;
    d(kZDot) = (vz_sp - x(kZDot)) / a_.vz_time_constant;
    d(kPsiDot) = (r_sp - x(kPsiDot)) / a_.yaw_rate_time_constant;
    d(kTheta) = x(kThetaDot);
    d(kThetaDot) = wn * wn * (theta_sp - th) - 2.0 * zeta * wn * x(kThetaDot);
    d(kPhi) = x(kPhiDot);
    d(kPhiDot) = wn * wn * (phi_sp - ph) - 2.0 * zeta * wn * x(kPhiDot);
    return d;
  }

  ArdronePlantParams a_;
  double dt_;
  DelayLine delay_;
  HoverHold hold_;
  State12 x_ = State12::Zero();
};

}  // namespace

std::unique_ptr<Plant> make_linear_plant(const ModelParams& m, double dt, const ArdronePlantParams& hover) {
  return std::make_unique<LinearPlant>(m, dt, hover);
}

ExactVerticalYaw exact_vertical_yaw(const ArdronePlantParams& a) {
  // zddot = (u_z vz_max - zdot) / tau_z and psiddot = (u_yaw r_max - psidot) / tau_psi (derivative()).
  return {a.control_vz_max / a.vz_time_constant, 1.0 / a.vz_time_constant, a.control_yaw / a.yaw_rate_time_constant,
          1.0 / a.yaw_rate_time_constant, a.command_delay + a.vertical_delay, a.command_delay};
}

std::unique_ptr<Plant> make_ardrone_plant(const ArdronePlantParams& a, double dt) {
  return std::make_unique<ArdronePlant>(a, dt);
}

std::unique_ptr<Plant> make_plant(PlantKind kind, const Params& p, const SimParams& s, double dt) {
  const ArdronePlantParams& a = s.ardrone;
  if (kind == PlantKind::kLinear)
    return make_linear_plant(require_section(p.model, p, "model", "the linear plant"), dt, a);
  return make_ardrone_plant(a, dt);
}

}  // namespace colibri::sim
