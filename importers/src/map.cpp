// Column maps: reading them, and applying them to a table.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/yaml_reader.hpp"
#include "colibri/importers/table.hpp"
#include "bracket.hpp"

namespace colibri::importers {
namespace {

constexpr const char* kMapSchema = "colibri-map/1";
constexpr const char* kCommand[] = {"u_vx", "u_vy", "u_z", "u_yaw"};
constexpr const char* kNav[] = {"vx", "vy", "z", "roll", "pitch", "yaw"};
constexpr const char* kTruth[] = {"gt_x", "gt_y", "gt_z", "gt_yaw", "gt_vx", "gt_vy", "gt_vz", "gt_yawrate"};

bool in(const char* const* names, std::size_t n, const std::string& s) {
  return std::any_of(names, names + n, [&](const char* x) { return s == x; });
}
bool is_angle(const std::string& target) {
  return target == "roll" || target == "pitch" || target == "yaw" || target == "gt_yaw";
}

ColumnRule read_rule(YamlMap& m, const std::string& target, const std::set<std::string>& defined) {
  ColumnRule r;
  r.target = target;
  r.line = yaml_line(m.node());
  auto earlier = [&](const char* key, const std::string& name) {
    if (!defined.count(name))
      m.fail_at(m.node()[key], m.join(key), "'" + name + "' is not a target mapped above (derived columns read earlier ones)");
  };
  m.expect({"column", "scale", "offset", "constant", "derivative", "window", "body", "world", "yaw"});
  if (m.has("column")) {
    r.kind = ColumnRule::Kind::kColumn;
    r.column = m.str("column");
    r.scale = m.num_or("scale", 1.0);
    r.offset = m.num_or("offset", 0.0);
    if (r.scale == 0.0) m.fail_at(m.node()["scale"], m.join("scale"), "a scale of 0 loses the column");
  } else if (m.has("constant")) {
    r.kind = ColumnRule::Kind::kConstant;
    r.value = m.num("constant");
  } else if (m.has("derivative")) {
    r.kind = ColumnRule::Kind::kDerivative;
    r.of = m.str("derivative");
    earlier("derivative", r.of);
    r.window_s = m.num("window");
    if (!(r.window_s > 0.0 && r.window_s <= 5.0)) m.fail_at(m.node()["window"], m.join("window"), "must be in (0, 5] s");
  } else if (m.has("body")) {
    r.kind = ColumnRule::Kind::kBody;
    const std::string axis = m.str("body");
    if (axis != "x" && axis != "y") m.fail_at(m.node()["body"], m.join("body"), "expected x or y");
    r.axis = axis == "x" ? 0 : 1;
    const YAML::Node w = m.get("world");
    if (!w.IsSequence() || w.size() != 2) m.fail_at(w, m.join("world"), "expected the two world-frame targets [x, y]");
    for (std::size_t i = 0; i < 2; ++i) {
      r.world[i] = w[i].Scalar();
      if (!defined.count(r.world[i])) m.fail_at(w, m.join("world"), "'" + r.world[i] + "' is not a target mapped above");
    }
    r.yaw = m.str("yaw");
    earlier("yaw", r.yaw);
  } else {
    m.fail("expected one of column, constant, derivative or body");
  }
  m.done();
  return r;
}

// Least-squares slope through the samples within +-half of t[i] (at least two on distinct times).
std::vector<double> derivative(const std::vector<double>& t, const std::vector<double>& y, double half) {
  const std::size_t n = t.size();
  std::vector<double> d(n, 0.0);
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (t[lo] < t[i] - half) ++lo;
    while (hi + 1 < n && t[hi + 1] <= t[i] + half) ++hi;
    std::size_t a = lo, b = hi;
    if (a == b) {  // a window with one sample: its neighbours
      a = i > 0 ? i - 1 : i;
      b = i + 1 < n ? i + 1 : i;
    }
    double st = 0, sy = 0;
    for (std::size_t k = a; k <= b; ++k) st += t[k], sy += y[k];
    const double m = static_cast<double>(b - a + 1), tm = st / m, ym = sy / m;
    double stt = 0, sty = 0;
    for (std::size_t k = a; k <= b; ++k) stt += (t[k] - tm) * (t[k] - tm), sty += (t[k] - tm) * (y[k] - ym);
    d[i] = stt > 0.0 ? sty / stt : 0.0;
  }
  return d;
}

}  // namespace

TableMap read_map(const std::filesystem::path& path, TableMap::Role role) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path.string() + ": cannot open the file");
  std::ostringstream ss;
  ss << f.rdbuf();
  TableMap map;
  map.source = path.string();
  map.role = role;
  const YAML::Node root = parse_yaml(ss.str(), map.source);
  if (!root.IsMap()) throw InputError(map.source + ":1: expected a column map (schema, time, columns)");
  YamlMap top(root, "", map.source);
  top.expect({"schema", "time", "columns"});
  if (const std::string schema = top.str("schema"); schema != kMapSchema)
    top.fail_at(root["schema"], "schema", "expected " + std::string(kMapSchema) + ", got \"" + schema + "\"");
  std::set<std::string> defined;
  {
    YamlMap tm = top.sub("time");
    map.time = read_rule(tm, "t", defined);
    if (map.time.kind != ColumnRule::Kind::kColumn) tm.fail("time must be a column (with a scale to seconds)");
  }
  YamlMap cols = top.sub("columns");
  for (auto it = cols.node().begin(); it != cols.node().end(); ++it) {
    const std::string target = it->first.Scalar();
    const bool known = in(kCommand, 4, target) || in(kNav, 6, target) || in(kTruth, 8, target);
    if (!known) cols.fail_at(it->first, cols.join(target), "not a flight-log column (u_*, vx, vy, z, roll, pitch, yaw, gt_*)");
    if (role == TableMap::Role::kTruth && !in(kTruth, 8, target))
      cols.fail_at(it->first, cols.join(target), "a truth map gives the gt_* columns only");
    YamlMap rm = cols.sub(target.c_str());
    map.rules.push_back(read_rule(rm, target, defined));
    defined.insert(target);
  }
  cols.done();
  top.done();
  auto need_all = [&](const char* const* names, std::size_t n, const char* group, bool required) {
    std::size_t have = 0;
    for (std::size_t i = 0; i < n; ++i) have += defined.count(names[i]);
    if (have == n || (have == 0 && !required)) return;
    for (std::size_t i = 0; i < n; ++i)
      if (!defined.count(names[i]))
        cols.fail(std::string("no '") + names[i] + "': " + group +
                  " (map a column, or {constant: 0} for what the source does not have)");
  };
  if (role == TableMap::Role::kLog) {
    need_all(kNav, 6, "the log needs vx, vy, z, roll, pitch and yaw", true);
    need_all(kCommand, 4, "the commands come all four or none", false);
    need_all(kTruth, 8, "the ground truth comes all eight gt_* or none", false);
  } else {
    need_all(kTruth, 8, "a truth map gives all eight gt_*", true);
  }
  return map;
}

const std::vector<double>* Mapped::get(const std::string& target) const {
  for (const auto& [name, v] : values)
    if (name == target) return &v;
  return nullptr;
}

Mapped apply_map(const Table& table, const TableMap& map) {
  Mapped out;
  out.source = table.source;
  out.lines = table.lines;
  auto column = [&](const ColumnRule& r) {
    const auto c = table.find(r.column);
    if (!c)
      throw InputError(map.source + ":" + std::to_string(r.line) + ": " + r.target + ": no column '" + r.column + "' in " +
                       table.source);
    std::vector<double> v = table.columns[*c];
    for (double& x : v) x = r.scale * x + r.offset;
    return v;
  };
  out.t = column(map.time);
  for (std::size_t i = 1; i < out.t.size(); ++i)
    if (!(out.t[i] > out.t[i - 1]))
      throw InputError(table.source + ":" + std::to_string(table.lines[i]) + ": column '" + map.time.column +
                       "': time does not increase (" + format_double(out.t[i]) + " s after " + format_double(out.t[i - 1]) + " s)");
  for (const ColumnRule& r : map.rules) {
    std::vector<double> v;
    switch (r.kind) {
      case ColumnRule::Kind::kColumn: v = column(r); break;
      case ColumnRule::Kind::kConstant: v.assign(out.t.size(), r.value); break;
      case ColumnRule::Kind::kDerivative: {
        const std::vector<double>& y = *out.get(r.of);
        v = derivative(out.t, is_angle(r.of) ? unwrap_angles(y) : y, 0.5 * r.window_s);
        out.notes.push_back(r.target + " = d/dt " + r.of + ", a line through " + format_fixed(r.window_s, 3) +
                            " s centred on each row (no lag; it averages over that window)");
        break;
      }
      case ColumnRule::Kind::kBody: {
        const std::vector<double>&wx = *out.get(r.world[0]), &wy = *out.get(r.world[1]), &yaw = *out.get(r.yaw);
        v.resize(out.t.size());
        for (std::size_t k = 0; k < v.size(); ++k) v[k] = rotate_yaw<double>(-yaw[k], Vec2(wx[k], wy[k]))(r.axis);
        out.notes.push_back(r.target + " = body " + (r.axis == 0 ? "x" : "y") + " of (" + r.world[0] + ", " + r.world[1] +
                            ") by " + r.yaw);
        break;
      }
    }
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw InputError(table.source + ":" + std::to_string(table.lines[i]) + ": " + r.target + " comes out not finite (map " +
                         map.source + ":" + std::to_string(r.line) + ")");
    out.values.emplace_back(r.target, std::move(v));
  }
  return out;
}

FlightLog to_log(const Mapped& m) {
  FlightLog log;
  log.source = m.source;
  const bool has_u = m.get("u_vx") != nullptr;
  log.groups.gt = m.get("gt_x") != nullptr;
  auto col = [&](const char* name) { return m.get(name); };
  log.rows.resize(m.t.size());
  for (std::size_t i = 0; i < m.t.size(); ++i) {
    LogRow& r = log.rows[i];
    r.t = m.t[i];
    r.nav.t = r.t;
    r.has_u = has_u;
    if (has_u)
      for (int a = 0; a < 4; ++a) {
        r.u(a) = (*col(kCommand[a]))[i];
        if (!(std::abs(r.u(a)) <= 1.0))
          throw InputError(m.source + ":" + (i < m.lines.size() ? std::to_string(m.lines[i]) : std::string("?")) + ": " +
                           kCommand[a] + " = " + format_double(r.u(a)) + " is outside [-1, 1] (the map's scale?)");
      }
    r.nav.vx_b = (*col("vx"))[i];
    r.nav.vy_b = (*col("vy"))[i];
    r.nav.z = (*col("z"))[i];
    r.nav.roll = (*col("roll"))[i];
    r.nav.pitch = (*col("pitch"))[i];
    r.nav.yaw = wrap_angle((*col("yaw"))[i]);
    if (log.groups.gt) {
      r.has_gt = true;
      for (int a = 0; a < 8; ++a) r.gt(a) = (*col(kTruth[a]))[i];
      r.gt(kPsi) = wrap_angle(r.gt(kPsi));
    }
  }
  return log;
}

Mapped truth_of(const FlightLog& log) {
  Mapped m;
  m.source = log.source;
  if (!log.groups.gt) throw InputError(log.source + ": no gt_* columns, so no truth to add");
  for (const char* n : kTruth) m.values.emplace_back(n, std::vector<double>{});
  for (const LogRow& r : log.rows) {
    if (!r.has_gt) continue;
    m.t.push_back(r.t);
    for (std::size_t a = 0; a < 8; ++a) m.values[a].second.push_back(r.gt(static_cast<int>(a)));
  }
  return m;
}

FlightLog add_truth(const FlightLog& log, const Mapped& truth, double offset_s) {
  FlightLog out = log;
  out.groups.gt = true;
  if (truth.t.size() < 2) throw InputError(truth.source + ": the truth needs at least two rows");
  std::array<std::vector<double>, 8> g;
  for (int a = 0; a < 8; ++a) g[static_cast<std::size_t>(a)] = *truth.get(kTruth[a]);
  g[kPsi] = unwrap_angles(g[kPsi]);
  const std::vector<double>& tt = truth.t;
  std::size_t k = 0;
  for (LogRow& r : out.rows) {
    const double t = r.t - offset_s;
    r.has_gt = t >= tt.front() && t <= tt.back();
    if (!r.has_gt) continue;
    const Bracket b = bracket(tt, t, k);
    for (std::size_t a = 0; a < 8; ++a) r.gt(static_cast<int>(a)) = (1.0 - b.w) * g[a][b.k] + b.w * g[a][b.k + 1];
    r.gt(kPsi) = wrap_angle(r.gt(kPsi));
  }
  return out;
}

}  // namespace colibri::importers
