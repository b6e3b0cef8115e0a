// The paper's four experiments and user missions from YAML (mission.hpp, docs/missions.md).
#include "colibri/missions/mission.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "colibri/core/error.hpp"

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

namespace {

AxisSignal constant(double v) { return AxisSignal{v, {}}; }
AxisSignal sine(double offset, double amplitude, double omega, double phase = 0.0) {
  return AxisSignal{offset, {Sinusoid{amplitude, omega, phase}}};
}

}  // namespace

std::vector<std::string> builtin_names() { return {"hover", "waypoints", "circle", "eight"}; }

std::unique_ptr<Mission> builtin(const std::string& name) {
  constexpr double kPi = std::numbers::pi;
  if (name == "hover") {
    // Experiment 1: hold (0, 0, 1.2, 0); pushes of 0.5 m/s every 10 s, in three directions.
    std::vector<Push> pushes = {{10.0, Vec3(0.5, 0.0, 0.0)}, {20.0, Vec3(0.0, -0.5, 0.0)}, {30.0, Vec3(-0.35, 0.35, 0.0)}};
    return std::make_unique<WaypointMission>("hover", std::vector<WaypointMission::Waypoint>{{Vec4(0, 0, 1.2, 0), 40.0}},
                                             pushes);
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

// YAML access that names file:line and the key on every error.
struct Reader {
  std::string file;
  [[noreturn]] void fail(const YAML::Node& at, const std::string& msg) const {
    const int line = at.Mark().line >= 0 ? at.Mark().line + 1 : 0;
    throw InputError(file + ":" + std::to_string(line) + ": " + msg);
  }
  double number(const YAML::Node& n, const std::string& key) const {
    if (!n || !n.IsScalar()) fail(n, key + ": expected a number");
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(n, key + ": not finite");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, key + ": not a number: \"" + n.Scalar() + "\"");
    }
  }
  void keys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where) const {
    if (!map.IsMap()) fail(map, where + ": expected a mapping");
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) fail(kv.first, where + ": unknown key '" + k + "'");
    }
  }
};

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

}  // namespace

std::unique_ptr<Mission> load(const std::string& name_or_path) {
  if (auto m = builtin(name_or_path)) return m;
  const std::filesystem::path path(name_or_path);
  if (!std::filesystem::exists(path)) {
    std::string names;
    for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
    throw InputError("mission '" + name_or_path + "': neither a builtin (" + names + ") nor a file");
  }
  Reader rd{path.string()};
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::ParserException& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const YAML::BadFile&) {
    throw InputError(path.string() + ": cannot read");
  }
  if (!root || !root.IsMap()) throw InputError(path.string() + ":1: a mission file is a mapping (docs/missions.md)");
  rd.keys(root, {"name", "duration", "waypoints", "sinusoids", "setpoints"}, "mission");
  const std::string name = root["name"] ? root["name"].as<std::string>() : path.stem().string();
  const int kinds = (root["waypoints"] ? 1 : 0) + (root["sinusoids"] ? 1 : 0) + (root["setpoints"] ? 1 : 0);
  if (kinds != 1) rd.fail(root, "mission: exactly one of waypoints, sinusoids, setpoints");
  if (const YAML::Node w = root["waypoints"]) {
    if (!w.IsSequence() || w.size() == 0) rd.fail(w, "waypoints: expected a non-empty list");
    std::vector<WaypointMission::Waypoint> wps;
    for (const YAML::Node& e : w) {
      rd.keys(e, {"x", "y", "z", "yaw", "dwell"}, "waypoint");
      WaypointMission::Waypoint p;
      p.x = Vec4(rd.number(e["x"], "x"), rd.number(e["y"], "y"), rd.number(e["z"], "z"), e["yaw"] ? rd.number(e["yaw"], "yaw") : 0.0);
      p.dwell_s = rd.number(e["dwell"], "dwell");
      if (!(p.dwell_s > 0)) rd.fail(e["dwell"], "dwell: must be > 0 s");
      if (!(p.x(2) > 0)) rd.fail(e["z"], "z: must be above the ground (> 0 m)");
      wps.push_back(p);
    }
    return std::make_unique<WaypointMission>(name, wps);
  }
  if (const YAML::Node s = root["sinusoids"]) {
    rd.keys(s, {"x", "y", "z", "yaw"}, "sinusoids");
    if (!root["duration"]) rd.fail(root, "mission: sinusoids need a duration (s)");
    const double duration = rd.number(root["duration"], "duration");
    if (!(duration > 0)) rd.fail(root["duration"], "duration: must be > 0 s");
    std::array<AxisSignal, 4> axes{};
    const char* names[4] = {"x", "y", "z", "yaw"};
    for (int a = 0; a < 4; ++a) {
      const YAML::Node n = s[names[a]];
      if (!n) continue;
      const std::string where = std::string("sinusoids.") + names[a];
      rd.keys(n, {"offset", "terms"}, where);
      AxisSignal& sig = axes[static_cast<std::size_t>(a)];
      if (n["offset"]) sig.offset = rd.number(n["offset"], where + ".offset");
      if (const YAML::Node terms = n["terms"]) {
        if (!terms.IsSequence()) rd.fail(terms, where + ".terms: expected a list");
        for (const YAML::Node& t : terms) {
          rd.keys(t, {"amplitude", "omega", "phase"}, where + ".terms");
          Sinusoid q;
          q.amplitude = rd.number(t["amplitude"], where + ".amplitude");
          q.omega = rd.number(t["omega"], where + ".omega");
          if (t["phase"]) q.phase = rd.number(t["phase"], where + ".phase");
          sig.terms.push_back(q);
        }
      }
    }
    if (!(axes[2].offset > 0)) rd.fail(s, "sinusoids.z.offset: the mean height must be > 0 m");
    return std::make_unique<ParametricMission>(name, axes, duration);
  }
  const YAML::Node sp = root["setpoints"];
  if (!sp.IsScalar()) rd.fail(sp, "setpoints: expected the path of a CSV file (t,x,y,z,yaw)");
  std::filesystem::path csv(sp.as<std::string>());
  if (csv.is_relative()) csv = path.parent_path() / csv;
  return setpoints_from_csv(name, csv);
}

}  // namespace colibri::missions
