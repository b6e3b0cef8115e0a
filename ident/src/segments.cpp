// Logs into segments, the commands each sample felt, and the excitation check (detail.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "detail.hpp"

namespace colibri::ident {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The command of `axis` in force at each of a segment's samples shifted back by `shift_s` (s),
// read along the log's timeline by one walk.
void delayed_commands(const Segment& s, double shift_s, int axis, std::vector<double>& out) {
  out.resize(s.t.size());
  std::array<bool, 4> axes{};
  axes[static_cast<std::size_t>(axis)] = true;
  CommandHistory::Reader commands(*s.commands, Vec4::Constant(shift_s), axes);
  for (std::size_t i = 0; i < s.t.size(); ++i) out[i] = commands.delayed(s.t[i])(axis);
}


SegmentCut fit_cut(const IdentOptions& opt) {
  SegmentCut c;
  c.gap_factor = opt.gap_factor;
  c.min_gap_s = opt.gap_min_s;
  c.from_hover = opt.from_hover;
  return c;
}

SegmentCut noise_cut(const IdentOptions& opt) {
  SegmentCut c = fit_cut(opt);
  c.gap_factor = std::max(c.gap_factor, 2.5);
  c.lost_max = 1;
  return c;
}

SegmentCut figures_cut(const IdentOptions& opt) {
  SegmentCut c;
  c.max_gap_s = opt.eval_gap_s;
  c.from_hover = opt.from_hover;
  return c;
}

std::vector<Segment> make_segments(const std::vector<FlightLog>& logs, const SegmentCut& cut) {
  std::vector<Segment> out;
  for (const auto& log : logs) {
    if (log.rows.size() < 2) continue;
    std::vector<double> dts;
    for (std::size_t i = 1; i < log.rows.size(); ++i) dts.push_back(log.rows[i].t - log.rows[i - 1].t);
    // On a regular clock a long step is a lost sample, and ends a segment. A jittered clock (over
    // 1 % of its steps long: the 30 Hz host times of a lab's logs step by up to 2 periods) steps
    // long all the time; there only a step over min_gap_s is a gap, the fit integrating over each
    // step at its own length.
    double gap = cut.max_gap_s;
    if (gap <= 0.0) {
      gap = cut.gap_factor * median(dts);
      const auto long_steps = std::count_if(dts.begin(), dts.end(), [&](double d) { return d > gap; });
      if (static_cast<double>(long_steps) > 0.01 * static_cast<double>(dts.size())) gap = std::max(gap, cut.min_gap_s);
    }
    // The commands flown: before the first, the first is taken as in force (or, from a hover,
    // none); a row without one leaves the last in force.
    auto timeline = std::make_shared<CommandHistory>();
    const auto first = std::find_if(log.rows.begin(), log.rows.end(), [](const LogRow& r) { return r.has_u; });
    timeline->push(std::numeric_limits<double>::lowest(), first != log.rows.end() && !cut.from_hover ? first->u : Vec4::Zero());
    for (const auto& r : log.rows)
      if (r.has_u) timeline->push(r.t, r.u);
    Segment seg;
    double yaw_prev = 0.0, yaw_unwrapped = 0.0;
    auto flush = [&] {
      if (seg.t.size() >= cut.min_samples) out.push_back(std::move(seg));
      seg = Segment{};
    };
    bool hovering = false;  // in a hover the flight runtime's safety commanded
    for (std::size_t i = 0; i < log.rows.size(); ++i) {
      const auto& r = log.rows[i];
      if (runtime_event(r.event, "hover:")) hovering = true;
      if (runtime_event(r.event, "resume:")) hovering = false;
      // The firmware's own take-off, landing and hover, and any row without a command: no model (2).
      if (!r.has_u || hovering || (r.has_link && !airborne_state(r.state))) {
        flush();
        continue;
      }
      const bool lost = r.has_link && i > 0 && log.rows[i - 1].has_link &&
                        (r.seq <= log.rows[i - 1].seq || r.seq - log.rows[i - 1].seq > static_cast<std::uint32_t>(cut.lost_max) + 1);
      if (!seg.t.empty() && (r.t - seg.t.back() > gap || lost)) flush();
      if (seg.t.empty()) {
        seg.source = log.source;
        seg.commands = timeline;
        yaw_unwrapped = r.nav.yaw;
      } else {
        yaw_unwrapped += wrap_angle(r.nav.yaw - yaw_prev);
      }
      yaw_prev = r.nav.yaw;
      seg.t.push_back(r.t);
      seg.u.push_back(r.u);
      seg.v_b.emplace_back(r.nav.vx_b, r.nav.vy_b);
      seg.v_w.push_back(rotate_yaw<double>(r.nav.yaw, Vec2(r.nav.vx_b, r.nav.vy_b)));
      seg.z.push_back(r.nav.z);
      seg.yaw.push_back(yaw_unwrapped);
    }
    flush();
  }
  return out;
}

void check_commands_and_clock(const std::vector<FlightLog>& logs, const IdentOptions& opt) {
  // Rows without a command (the firmware's own take-off and landing in a flight's log) are left out
  // of the fit; a log with none at all cannot be fitted.
  for (const auto& log : logs)
    if (std::none_of(log.rows.begin(), log.rows.end(), [](const LogRow& r) { return r.has_u; }))
      throw InputError(log.source + ": no data row has a command (u_* empty): identification needs the commands that were "
                       "flown; a capture without the command port cannot be identified from");
  if (opt.force) return;
  // A sampling clock never steps by less than half its period; arrival times do, all the time.
  for (const auto& log : logs) {
    if (log.rows.size() < 3) continue;
    std::vector<double> dts;
    for (std::size_t i = 1; i < log.rows.size(); ++i) dts.push_back(log.rows[i].t - log.rows[i - 1].t);
    const double period = median(dts);
    const auto short_steps = static_cast<std::size_t>(std::count_if(dts.begin(), dts.end(), [&](double d) { return d < 0.5 * period; }));
    if (short_steps * 100 <= dts.size()) continue;
    std::ostringstream m;
    m.precision(3);
    m << log.source << ": t is not a sampling clock: " << short_steps << " of " << dts.size() << " steps ("
      << 100.0 * static_cast<double>(short_steps) / static_cast<double>(dts.size()) << " %) are under half the median period of "
      << 1e3 * period << " ms, as arrival times are; identification would fit the link's jitter (colibri import puts a capture on "
      << "the drone's clock; --force fits it anyway)";
    throw InputError(m.str());
  }
}

bool runtime_event(std::string_view events, std::string_view prefix) {
  for (std::size_t at = 0; at < events.size();) {
    if (events.substr(at, prefix.size()) == prefix) return true;
    const std::size_t next = events.find("; ", at);
    if (next == std::string_view::npos) break;
    at = next + 2;
  }
  return false;
}

std::array<std::string, 4> excitation_problems(const std::vector<Segment>& segs, const IdentOptions& opt) {
  static const char* names[4] = {"u_vx", "u_vy", "u_z", "u_yaw"};
  std::array<std::string, 4> out;
  for (int a = 0; a < 4; ++a) {
    double s = 0, s2 = 0;
    std::size_t n = 0;
    // Moves to a new level: a random multi-level excitation and a pulse test both step the
    // command between levels; a hold loop's small corrections rarely move it that far.
    int moves = 0;
    for (const auto& seg : segs) {
      double level = seg.u.empty() ? 0.0 : seg.u.front()(a);
      for (const Vec4& uv : seg.u) {
        const double u = uv(a);
        s += u;
        s2 += u * u;
        ++n;
        if (std::abs(u - level) >= opt.min_level_step) {
          ++moves;
          level = u;
        }
      }
    }
    const double mean = n ? s / static_cast<double>(n) : 0.0;
    const double sd = n ? std::sqrt(std::max(0.0, s2 / static_cast<double>(n) - mean * mean)) : 0.0;
    const bool var_ok = sd >= opt.min_command_std, moves_ok = moves >= opt.min_level_changes;
    if (var_ok && moves_ok) continue;
    std::ostringstream m;
    m.precision(3);
    m << "ident: axis " << names[a] << " is not excited in the stretches that can be fitted (airborne, without gaps):";
    if (!var_ok) m << " command standard deviation " << sd << " (needs >= " << opt.min_command_std << ")";
    if (!var_ok && !moves_ok) m << " and";
    if (!moves_ok)
      m << " " << moves << " changes of level by " << opt.min_level_step << " or more (needs >= " << opt.min_level_changes << ")";
    m << "; fly with excitation on " << names[a] << " (colibri simulate excite shows one way)";
    out[static_cast<std::size_t>(a)] = m.str();
  }
  return out;
}

}  // namespace colibri::ident
