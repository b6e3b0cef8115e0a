// The paper's four experiments and user missions from YAML (mission.hpp, docs/missions.md).
#include "colibri/missions/mission.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

#include "colibri/core/error.hpp"
#include "colibri/core/yaml_reader.hpp"

namespace colibri::missions {

std::vector<Push> sorted_pushes(std::vector<Push> pushes) {
  std::stable_sort(pushes.begin(), pushes.end(), [](const Push& a, const Push& b) { return a.t < b.t; });
  return pushes;
}

std::vector<Push> push_schedule(const Mission& m, std::vector<Push> base) {
  for (const Push& p : m.pushes()) base.push_back(p);
  return sorted_pushes(std::move(base));
}

ParametricMission::ParametricMission(std::string name, std::array<AxisSignal, 4> axes, double duration_s)
    : name_(std::move(name)), axes_(std::move(axes)), duration_(duration_s) {}

Reference ParametricMission::at(double t) const {
  Reference r;
  for (int a = 0; a < 4; ++a) {
    const AxisSignal& s = axes_[static_cast<std::size_t>(a)];
    r.x(a) = s.offset;
    for (const Sinusoid& q : s.terms) {
      const double ph = q.omega * t + q.phase;
      r.x(a) += q.amplitude * std::sin(ph);
      r.xd(a) += q.amplitude * q.omega * std::cos(ph);
      r.xdd(a) -= q.amplitude * q.omega * q.omega * std::sin(ph);
    }
  }
  return r;
}

WaypointMission::WaypointMission(std::string name, std::vector<Waypoint> wps, std::vector<Push> pushes)
    : name_(std::move(name)), wps_(std::move(wps)), pushes_(std::move(pushes)) {
  if (wps_.empty()) throw InputError("mission " + name_ + ": no waypoints");
}

Reference WaypointMission::at(double t) const {
  Reference r;
  double t_end = 0.0;
  r.x = wps_.back().x;
  for (const Waypoint& w : wps_) {
    t_end += w.dwell_s;
    if (t < t_end) {
      r.x = w.x;
      break;
    }
  }
  return r;
}

double WaypointMission::duration() const {
  double d = 0.0;
  for (const Waypoint& w : wps_) d += w.dwell_s;
  return d;
}

std::vector<Mission::Corner> WaypointMission::corners() const {
  std::vector<Corner> out;
  double t = 0.0;
  for (const Waypoint& w : wps_) {
    out.push_back({t, t + w.dwell_s, w.x});
    t += w.dwell_s;
  }
  return out;
}

SetpointMission::SetpointMission(std::string name, std::vector<double> t, std::vector<Vec4> x)
    : name_(std::move(name)), t_(std::move(t)), x_(std::move(x)) {
  if (t_.size() < 2 || t_.size() != x_.size()) throw InputError("mission " + name_ + ": needs at least two set-points");
}

Reference SetpointMission::at(double t) const {
  Reference r;
  if (t <= t_.front()) {
    r.x = x_.front();
    return r;
  }
  if (t >= t_.back()) {
    r.x = x_.back();
    return r;
  }
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - t_.begin()) - 1;
  const double h = t_[i + 1] - t_[i];
  r.xd = (x_[i + 1] - x_[i]) / h;
  // Yaw interpolated along the short way round.
  r.xd(3) = wrap_angle(x_[i + 1](3) - x_[i](3)) / h;
  r.x = x_[i] + r.xd * (t - t_[i]);
  r.x(3) = wrap_angle(r.x(3));
  return r;
}

SequenceMission::SequenceMission(std::string name, std::vector<Part> parts, int repeat)
    : name_(std::move(name)), parts_(std::move(parts)), repeat_(repeat) {
  if (parts_.empty()) throw InputError("mission " + name_ + ": a sequence needs at least one mission");
  if (repeat_ < 1) throw InputError("mission " + name_ + ": repeat must be >= 1");
  for (const Part& p : parts_) {
    if (!p.mission || !(p.duration_s > 0.0) || !std::isfinite(p.duration_s))
      throw InputError("mission " + name_ + ": every part needs a duration > 0 s");
    period_ += p.duration_s;
  }
}

Reference SequenceMission::at(double t) const {
  if (t < 0.0) return parts_.front().mission->at(t);
  if (t >= duration()) {
    const double before = duration() - parts_.back().duration_s;
    return parts_.back().mission->at(t - before);
  }
  double local = std::fmod(t, period_);
  for (const Part& p : parts_) {
    if (local < p.duration_s) return p.mission->at(local);
    local -= p.duration_s;
  }
  return parts_.back().mission->at(parts_.back().duration_s);  // fmod's rounding at a period's end
}

std::vector<Push> SequenceMission::pushes() const {
  std::vector<Push> out;
  each_part([&](const Part& p, double t0) {
    for (Push q : p.mission->pushes())
      if (q.t >= 0.0 && q.t < p.duration_s) {
        q.t += t0;
        out.push_back(q);
      }
  });
  return out;
}

std::vector<Mission::Corner> SequenceMission::corners() const {
  std::vector<Corner> out;
  each_part([&](const Part& p, double t0) {
    for (Corner c : p.mission->corners())
      if (c.t_start < p.duration_s) {
        c.t_start += t0;
        c.t_end = std::min(c.t_end, p.duration_s) + t0;
        out.push_back(c);
      }
  });
  return out;
}

namespace {

AxisSignal constant(double v) { return AxisSignal{v, {}}; }
AxisSignal sine(double offset, double amplitude, double omega, double phase = 0.0) {
  return AxisSignal{offset, {Sinusoid{amplitude, omega, phase}}};
}

}  // namespace

std::vector<std::string> builtin_names() { return {"hover", "waypoints", "circle", "eight", "excite"}; }

std::unique_ptr<Mission> builtin(const std::string& name) {
  constexpr double kPi = std::numbers::pi;
  if (name == "hover") {
    // Experiment 1: hold (0, 0, 1.2, 0); pushes of 0.5 m/s every 10 s, in three directions.
    std::vector<Push> pushes = {{10.0, Vec3(0.5, 0.0, 0.0)}, {20.0, Vec3(0.0, -0.5, 0.0)}, {30.0, Vec3(-0.35, 0.35, 0.0)}};
    return std::make_unique<WaypointMission>("hover", std::vector<WaypointMission::Waypoint>{{Vec4(0, 0, 1.2, 0), 40.0}},
                                             pushes);
  }
  if (name == "excite") {
    // The identification flight's hold: experiment 1's point, no pushes; `fly excite` adds the
    // excitation (flight/excitation.hpp).
    return std::make_unique<WaypointMission>("excite", std::vector<WaypointMission::Waypoint>{{Vec4(0, 0, 1.2, 0), 120.0}});
  }
  if (name == "waypoints") {
    // Experiment 2: a house in a plane tilted towards the mark (which faces -x from x = 2.5 m):
    // floor 1 m wide at 0.8 m, walls to 1.4 m, roof apex 1.8 m, the roof corners 0.5 m nearer the
    // mark; a corner every 5 s, back to the start.
    const std::vector<Vec4> c = {Vec4(0.0, -0.5, 0.8, 0), Vec4(0.0, 0.5, 0.8, 0), Vec4(0.5, 0.5, 1.4, 0),
                                 Vec4(0.5, 0.0, 1.8, 0), Vec4(0.5, -0.5, 1.4, 0), Vec4(0.0, -0.5, 0.8, 0)};
    std::vector<WaypointMission::Waypoint> w;
    for (const Vec4& x : c) w.push_back({x, 5.0});
    return std::make_unique<WaypointMission>("waypoints", w);
  }
  if (name == "circle") {
    // Experiment 3: X_d = [sin 0.8t, cos 0.8t, 1.2, 0].
    return std::make_unique<ParametricMission>(
        "circle", std::array<AxisSignal, 4>{sine(0, 1, 0.8), sine(0, 1, 0.8, kPi / 2), constant(1.2), constant(0.0)}, 60.0);
  }
  if (name == "eight") {
    // Experiment 4: X_d = [0.5 sin 0.8t, sin 0.4t, 1.2 + 0.5 sin 0.4t, -(pi/6) sin 0.4t].
    return std::make_unique<ParametricMission>(
        "eight", std::array<AxisSignal, 4>{sine(0, 0.5, 0.8), sine(0, 1, 0.4), sine(1.2, 0.5, 0.4), sine(0, -kPi / 6, 0.4)},
        60.0);
  }
  return nullptr;
}

namespace {

std::unique_ptr<Mission> setpoints_from_csv(const std::string& name, const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in) throw InputError(csv.string() + ": cannot open set-point file");
  std::string line;
  std::size_t no = 0;
  std::vector<double> t;
  std::vector<Vec4> x;
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (no == 1) {
      if (line != "t,x,y,z,yaw") throw InputError(csv.string() + ":1: header must be t,x,y,z,yaw, got \"" + line + "\"");
      continue;
    }
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    double v[5];
    for (int i = 0; i < 5; ++i) {
      if (!std::getline(ss, cell, ',')) throw InputError(csv.string() + ":" + std::to_string(no) + ": expected 5 values");
      char* end = nullptr;
      v[i] = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0' || !std::isfinite(v[i]))
        throw InputError(csv.string() + ":" + std::to_string(no) + ":" + std::to_string(i + 1) + ": not a number: \"" + cell + "\"");
    }
    if (std::getline(ss, cell, ',')) throw InputError(csv.string() + ":" + std::to_string(no) + ": more than 5 values");
    if (!t.empty() && !(v[0] > t.back()))
      throw InputError(csv.string() + ":" + std::to_string(no) + ": t must increase (" + std::to_string(v[0]) + " after " +
                       std::to_string(t.back()) + ")");
    t.push_back(v[0]);
    x.emplace_back(v[1], v[2], v[3], v[4]);
  }
  if (t.size() < 2) throw InputError(csv.string() + ": needs at least two set-points");
  return std::make_unique<SetpointMission>(name, t, x);
}

// A sequence's parts may be sequences in files of their own: this deep and no deeper (a file
// that names itself would otherwise never end).
constexpr int kMaxNesting = 8;

std::unique_ptr<Mission> load_nested(const std::string& name_or_path, int depth);

std::unique_ptr<Mission> sequence_from_yaml(const std::string& name, YamlMap& top, const std::filesystem::path& dir, int depth) {
  const YAML::Node list = top.list("sequence", "mission names or {mission, duration}");
  if (list.size() == 0) top.fail_at(list, "sequence", "expected a non-empty list");
  std::vector<SequenceMission::Part> parts;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "sequence[" + std::to_string(i) + "]";
    std::string ref;
    std::optional<double> duration;
    if (list[i].IsScalar()) {
      ref = list[i].as<std::string>();
    } else {
      YamlMap e = top.item(list, "sequence", i);
      e.expect({"mission", "duration"});
      ref = e.str("mission");
      if (e.has("duration")) {
        duration = e.num("duration");
        if (!(*duration > 0)) e.fail_at(list[i]["duration"], e.join("duration"), "must be > 0 s");
      }
      e.done();
    }
    // A builtin by its name; a file relative to this one.
    std::string path = ref;
    if (!builtin(ref) && std::filesystem::path(ref).is_relative()) path = (dir / ref).string();
    std::shared_ptr<const Mission> part;
    try {
      if (depth >= kMaxNesting) throw InputError("sequences nested more than " + std::to_string(kMaxNesting) + " deep (a file that names itself?)");
      part = load_nested(path, depth + 1);
    } catch (const InputError& e) {
      top.fail_at(list[i], where, e.what());
    }
    parts.push_back({part, duration.value_or(part->duration())});
  }
  int repeat = 1;
  if (top.has("repeat")) {
    const YAML::Node n = top.node()["repeat"];
    const double r = top.num("repeat");
    if (!(r >= 1 && r <= 1e6 && r == std::floor(r))) top.fail_at(n, "repeat", "must be a whole number >= 1");
    repeat = static_cast<int>(r);
  }
  top.done();
  return std::make_unique<SequenceMission>(name, std::move(parts), repeat);
}

std::unique_ptr<Mission> load_nested(const std::string& name_or_path, int depth) {
  if (auto m = builtin(name_or_path)) return m;
  const std::filesystem::path path(name_or_path);
  if (!std::filesystem::exists(path)) {
    std::string names;
    for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
    throw InputError("mission '" + name_or_path + "': neither a builtin (" + names + ") nor a file");
  }
  // A directory or a device (/dev/zero) is no mission file, and reading one may never end.
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string() + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string file = path.string();
  const YAML::Node root = parse_yaml(text.str(), file);
  if (!root || !root.IsMap()) throw InputError(file + ":1: a mission file is a mapping (docs/missions.md)");
  YamlMap top(root, "", file);
  const std::string name = top.has("name") ? top.str("name") : path.stem().string();
  const int kinds = (top.has("waypoints") ? 1 : 0) + (top.has("sinusoids") ? 1 : 0) + (top.has("setpoints") ? 1 : 0) +
                    (top.has("sequence") ? 1 : 0);
  if (kinds != 1) top.fail("exactly one of waypoints, sinusoids, setpoints, sequence");
  if (top.has("sequence")) return sequence_from_yaml(name, top, path.parent_path(), depth);
  if (top.has("waypoints")) {
    const YAML::Node w = top.list("waypoints", "{x, y, z, yaw, dwell}");
    if (w.size() == 0) top.fail_at(w, "waypoints", "expected a non-empty list");
    std::vector<WaypointMission::Waypoint> wps;
    for (std::size_t i = 0; i < w.size(); ++i) {
      YamlMap e = top.item(w, "waypoints", i);
      e.expect({"x", "y", "z", "yaw", "dwell"});
      WaypointMission::Waypoint p;
      p.x = Vec4(e.num("x"), e.num("y"), e.num("z"), e.num_or("yaw", 0.0));
      p.dwell_s = e.num("dwell");
      e.done();
      if (!(p.dwell_s > 0)) e.fail_at(w[i]["dwell"], e.join("dwell"), "must be > 0 s");
      if (!(p.x(2) > 0)) e.fail_at(w[i]["z"], e.join("z"), "must be above the ground (> 0 m)");
      wps.push_back(p);
    }
    top.done();
    return std::make_unique<WaypointMission>(name, wps);
  }
  if (top.has("sinusoids")) {
    YamlMap s = top.sub("sinusoids");
    if (!top.has("duration")) top.fail("sinusoids need a duration (s)");
    const double duration = top.num("duration");
    if (!(duration > 0)) top.fail_at(root["duration"], "duration", "must be > 0 s");
    std::array<AxisSignal, 4> axes{};
    const char* names[4] = {"x", "y", "z", "yaw"};
    for (int a = 0; a < 4; ++a) {
      if (!s.has(names[a])) continue;
      YamlMap n = s.sub(names[a]);
      AxisSignal& sig = axes[static_cast<std::size_t>(a)];
      sig.offset = n.num_or("offset", 0.0);
      if (n.has("terms")) {
        const YAML::Node terms = n.list("terms", "{amplitude, omega, phase}");
        for (std::size_t i = 0; i < terms.size(); ++i) {
          YamlMap t = n.item(terms, "terms", i);
          t.expect({"amplitude", "omega", "phase"});
          sig.terms.push_back(Sinusoid{t.num("amplitude"), t.num("omega"), t.num_or("phase", 0.0)});
          t.done();
        }
      }
      n.done();
    }
    s.done();
    top.done();
    if (!(axes[2].offset > 0)) s.fail("z.offset: the mean height must be > 0 m");
    return std::make_unique<ParametricMission>(name, axes, duration);
  }
  const std::string sp = top.str("setpoints");
  top.done();
  std::filesystem::path csv(sp);
  if (csv.is_relative()) csv = path.parent_path() / csv;
  return setpoints_from_csv(name, csv);
}

}  // namespace

std::unique_ptr<Mission> load(const std::string& name_or_path) { return load_nested(name_or_path, 0); }

}  // namespace colibri::missions
