// CSV tables under a column map into flight logs; two clocks lined up by altitude; the shipped maps
// on the real fixtures.
#include <gtest/gtest.h>
#include <matio.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/importers/table.hpp"
#include "test_helpers.hpp"

namespace colibri::importers {
namespace {

using colibri::testing::TempDir;
using colibri::testing::write_text;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kNavMap = R"(schema: colibri-map/1
time: {column: time_ms, scale: 0.001}
columns:
  u_vx: {column: pitch_cmd, scale: -1}
  u_vy: {constant: 0}
  u_z: {constant: 0}
  u_yaw: {constant: 0}
  gt_x: {column: px}
  gt_y: {column: py}
  gt_z: {column: pz, offset: -0.5}
  gt_yaw: {column: heading}
  gt_vx: {derivative: gt_x, window: 0.05}
  gt_vy: {derivative: gt_y, window: 0.05}
  gt_vz: {derivative: gt_z, window: 0.05}
  gt_yawrate: {derivative: gt_yaw, window: 0.05}
  vx: {body: x, world: [gt_vx, gt_vy], yaw: gt_yaw}
  vy: {body: y, world: [gt_vx, gt_vy], yaw: gt_yaw}
  z: {column: pz}
  roll: {constant: 0}
  pitch: {constant: 0}
  yaw: {column: heading}
)";

// 2 s at 50 Hz: x = 0.3 t, y = -0.1 t, heading 90 deg turning at 0.2 rad/s across +-pi.
std::string nav_table() {
  std::ostringstream s;
  s.precision(17);
  s << "time_ms,pitch_cmd,px,py,pz,heading\n";
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.02 * i;
    const double h = std::remainder(3.0 + 0.2 * t, 2.0 * std::numbers::pi);
    s << 1000.0 * t << "," << (i < 50 ? 0.25 : -0.25) << "," << 0.3 * t << "," << -0.1 * t << ",1.5," << h << "\n";
  }
  return s.str();
}

TEST(Importers, MapsScalesDerivesAndRotates) {
  TempDir dir;
  write_text(dir / "t.csv", nav_table());
  write_text(dir / "m.yaml", kNavMap);
  const Mapped m = apply_map(read_table(dir / "t.csv"), read_map(dir / "m.yaml", TableMap::Role::kLog));
  const FlightLog log = to_log(m);
  ASSERT_EQ(log.rows.size(), 101u);
  EXPECT_TRUE(log.groups.gt);
  const LogRow& r = log.rows[60];
  EXPECT_NEAR(r.t, 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(r.u(0), 0.25);  // the sign of the map
  EXPECT_DOUBLE_EQ(r.gt(kZ), 1.0);  // the offset
  EXPECT_NEAR(r.gt(kXDot), 0.3, 1e-9);
  EXPECT_NEAR(r.gt(kYDot), -0.1, 1e-9);
  // The heading crosses pi near t = 0.71 s: the derivative sees the unwrapped angle.
  EXPECT_NEAR(log.rows[36].gt(kPsiDot), 0.2, 1e-9);
  // Body frame: v_b = R(-psi) v_w.
  const double psi = r.gt(kPsi);
  EXPECT_NEAR(r.nav.vx_b, std::cos(psi) * 0.3 + std::sin(psi) * -0.1, 1e-9);
  EXPECT_NEAR(r.nav.vy_b, -std::sin(psi) * 0.3 + std::cos(psi) * -0.1, 1e-9);
  EXPECT_EQ(m.notes.size(), 6u);  // four derivatives, two rotations
}

TEST(Importers, BadTablesAndMapsNameThePlace) {
  TempDir dir;
  write_text(dir / "m.yaml", kNavMap);
  const TableMap map = read_map(dir / "m.yaml", TableMap::Role::kLog);
  write_text(dir / "a.csv", "time_ms,pitch_cmd,px,py,pz,heading\n0,0,0,0,1,0\n20,0,0,x1,1,0\n");
  EXPECT_EQ(error_of([&] { read_table(dir / "a.csv"); }), (dir / "a.csv").string() + ":3:4: column 'py': not a finite number: \"x1\"");
  write_text(dir / "b.csv", "time_ms,pitch_cmd,px,py,pz,heading\n0,0,0,0,1,0\n20,0,0,0,1,0\n20,0,0,0,1,0\n");
  EXPECT_EQ(error_of([&] { apply_map(read_table(dir / "b.csv"), map); }),
            (dir / "b.csv").string() + ":4: column 'time_ms': time does not increase (0.02 s after 0.02 s)");
  write_text(dir / "c.csv", "time_ms,pitch_cmd,px,py,heading\n0,0,0,0,0\n");
  EXPECT_EQ(error_of([&] { apply_map(read_table(dir / "c.csv"), map); }),
            (dir / "m.yaml").string() + ":10: gt_z: no column 'pz' in " + (dir / "c.csv").string());
  // A command the log cannot hold, named at its line.
  write_text(dir / "e.csv", "time_ms,pitch_cmd,px,py,pz,heading\n0,0,0,0,1,0\n20,8,0,0,1,0\n");
  EXPECT_EQ(error_of([&] { to_log(apply_map(read_table(dir / "e.csv"), map)); }),
            (dir / "e.csv").string() + ":3: u_vx = -8 is outside [-1, 1] (the map's scale?)");
  write_text(dir / "d.csv", "t,a\n0,1\n1,2,3\n");
  EXPECT_EQ(error_of([&] { read_table(dir / "d.csv"); }), (dir / "d.csv").string() + ":3: 3 cells, the header has 2");

  auto map_error = [&](const std::string& text) {
    write_text(dir / "bad.yaml", text);
    return error_of([&] { read_map(dir / "bad.yaml", TableMap::Role::kLog); });
  };
  const std::string bad = (dir / "bad.yaml").string();
  EXPECT_EQ(map_error("schema: colibri-map/1\ntime: {column: t}\ncolumns:\n  vx: {derivative: gt_x, window: 0.1}\n"),
            bad + ":4: columns.vx.derivative: 'gt_x' is not a target mapped above (derived columns read earlier ones)");
  EXPECT_EQ(map_error("schema: colibri-map/1\ntime: {column: t}\ncolumns:\n  speed: {column: v}\n"),
            bad + ":4: columns.speed: not a flight-log column (u_*, vx, vy, z, roll, pitch, yaw, gt_*)");
  EXPECT_EQ(map_error("schema: colibri-map/1\ntime: {column: t}\ncolumns:\n  vx: {column: a}\n  vy: {column: b}\n  z: {column: c}\n"
                      "  roll: {constant: 0}\n  pitch: {constant: 0}\n"),
            bad + ":4: columns: no 'yaw': the log needs vx, vy, z, roll, pitch and yaw (map a column, or {constant: 0} for what "
                  "the source does not have)");
  EXPECT_EQ(map_error("schema: colibri-map/1\ntime: {column: t}\ncolumns:\n  vx: {colum: a}\n"),
            bad + ":4: columns.vx: expected one of column, constant, derivative or body");
  EXPECT_EQ(map_error("schema: colibri-map/2\ntime: {column: t}\ncolumns: {}\n"),
            bad + ":1: schema: expected colibri-map/1, got \"colibri-map/2\"");
}

// A log whose z is a take-off and a wander, and a truth of the same motion on a clock 0.237 s
// behind, sampled at other times.
// nav_table's numbers as a lab's MATLAB script would save them: a row vector of times, a matrix
// with one column per series, and the command as single precision in a struct.
void write_nav_mat(const std::filesystem::path& path, mat_ft version) {
  constexpr std::size_t n = 101;
  std::vector<double> t(n), state(4 * n);
  std::vector<float> pitch(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = 0.02 * static_cast<double>(i);
    t[i] = 1000.0 * ti;
    const double row[4] = {0.3 * ti, -0.1 * ti, 1.5, std::remainder(3.0 + 0.2 * ti, 2.0 * std::numbers::pi)};
    for (std::size_t c = 0; c < 4; ++c) state[i + c * n] = row[c];  // column-major
    pitch[i] = i < 50 ? 0.25f : -0.25f;
  }
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr);
  std::size_t row_dims[2] = {1, n}, state_dims[2] = {n, 4}, one[2] = {1, 1};
  matvar_t* vt = Mat_VarCreate("t_ms", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, row_dims, t.data(), 0);
  matvar_t* vs = Mat_VarCreate("state", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, state_dims, state.data(), 0);
  const char* fields[2] = {"pitch", nullptr};
  matvar_t* lab = Mat_VarCreateStruct2("lab", 2, one, fields);
  Mat_VarSetStructFieldByName(lab, "pitch", 0, Mat_VarCreate(nullptr, MAT_C_SINGLE, MAT_T_SINGLE, 2, row_dims, pitch.data(), 0));
  for (matvar_t* v : {vt, vs, lab}) {
    EXPECT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  Mat_Close(mat);
}

// kNavMap with the .mat's names for its columns.
std::string nav_mat_map() {
  std::string m = kNavMap;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"column: time_ms", "column: t_ms"},
                                 {"column: pitch_cmd", "column: lab.pitch"},
                                 {"column: px", "column: \"state(:,1)\""},
                                 {"column: py", "column: \"state(:,2)\""},
                                 {"column: pz", "column: \"state(:,3)\""},
                                 {"column: heading", "column: \"state(:,4)\""}})
    for (std::size_t at = m.find(from); at != std::string::npos; at = m.find(from, at + to.size())) m.replace(at, from.size(), to);
  return m;
}

TEST(Importers, AMatlabFileV5OrV73GivesWhatTheSameNumbersInACsvGive) {
  TempDir dir;
  write_text(dir / "t.csv", nav_table());
  write_text(dir / "m.yaml", kNavMap);
  write_text(dir / "mat.yaml", nav_mat_map());
  const Mapped from_csv = apply_map(read_table(dir / "t.csv"), read_map(dir / "m.yaml", TableMap::Role::kLog));
  const TableMap mat_map = read_map(dir / "mat.yaml", TableMap::Role::kLog);
  for (const auto& [name, version] : {std::pair{"v5.mat", MAT_FT_MAT5}, std::pair{"v73.mat", MAT_FT_MAT73}}) {
    write_nav_mat(dir / name, version);
    // v7.3 is HDF5 behind a 512-byte MATLAB header: the file is the format it says.
    EXPECT_EQ(colibri::testing::read_text(dir / name).substr(512, 4) == "\x89HDF", version == MAT_FT_MAT73) << name;
    const Table table = read_source(dir / name, mat_map);
    ASSERT_EQ(table.rows(), 101u) << name;
    EXPECT_EQ(table.lines.back(), 101u);  // a sample's place is its index
    const Mapped from_mat = apply_map(table, mat_map);
    ASSERT_EQ(from_mat.t.size(), from_csv.t.size());
    for (std::size_t i = 0; i < from_csv.t.size(); ++i) EXPECT_NEAR(from_mat.t[i], from_csv.t[i], 1e-12) << name << " row " << i;
    for (const char* target : {"u_vx", "gt_x", "gt_y", "gt_z", "gt_yaw", "vx", "vy", "z", "yaw"}) {
      const std::vector<double>& a = *from_mat.get(target);
      const std::vector<double>& b = *from_csv.get(target);
      for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-9) << name << " " << target << " row " << i;
    }
    EXPECT_EQ(to_log(from_mat).rows.size(), 101u);
  }
}

TEST(Importers, ABadMatlabFileOrMapNamesTheVariableAndTheMapsLine) {
  TempDir dir;
  write_nav_mat(dir / "lab.mat", MAT_FT_MAT5);
  auto error_with = [&](const std::string& from, const std::string& to) {
    std::string text = nav_mat_map();
    text.replace(text.find(from), from.size(), to);
    write_text(dir / "bad.yaml", text);
    const TableMap map = read_map(dir / "bad.yaml", TableMap::Role::kLog);
    return error_of([&] { apply_map(read_source(dir / "lab.mat", map), map); });
  };
  const std::string mat = (dir / "lab.mat").string(), yaml = (dir / "bad.yaml").string();
  EXPECT_EQ(error_with("lab.pitch", "pitch_cmd"), mat + ": no variable 'pitch_cmd' (" + yaml + ":4); it holds t_ms, state, lab");
  EXPECT_EQ(error_with("lab.pitch", "lab.roll"), mat + ": lab has no field 'roll' (" + yaml + ":4)");
  EXPECT_EQ(error_with("lab.pitch", "t_ms.x"), mat + ": t_ms is not a struct, so it has no field 'x' (" + yaml + ":4)");
  EXPECT_EQ(error_with("\"state(:,1)\"", "state"),
            mat + ": state is a 101x4 matrix: name its column, state(:,k), or its row, state(k,:) (" + yaml + ":8)");
  EXPECT_EQ(error_with("state(:,2)", "state(:,5)"), mat + ": state has 4 columns, not 5 (" + yaml + ":9)");
  EXPECT_EQ(error_with("state(:,2)", "state(2,:)"), mat + ": state(2,:) has 4 samples, t_ms 101: every series must be as long (" + yaml + ":9)");
  EXPECT_EQ(error_with("state(:,2)", "state(:,x)"), yaml + ":9: 'state(:,x)': the index must be a whole number from 1");
  // A header that declares more than the file holds (t_ms as 1 x 2^28 doubles, 2 GB, in a 4 kB
  // file) is refused before anything is sized by it. Uncompressed v5: the first variable's
  // dimensions follow the 128-byte header, its tag and its array flags.
  std::string bytes = colibri::testing::read_text(dir / "lab.mat");
  ASSERT_EQ(bytes.substr(160, 8), std::string("\x01\x00\x00\x00\x65\x00\x00\x00", 8));  // 1 x 101
  bytes.replace(164, 4, std::string("\x00\x00\x00\x10", 4));
  write_text(dir / "huge.mat", bytes);
  write_text(dir / "ok.yaml", nav_mat_map());
  const TableMap ok = read_map(dir / "ok.yaml", TableMap::Role::kLog);
  EXPECT_EQ(error_of([&] { read_source(dir / "huge.mat", ok); }),
            (dir / "huge.mat").string() + ": t_ms declares a 1x268435456 array (2147.5 MB), more than its " + std::to_string(bytes.size()) +
                "-byte file can hold: the file is damaged");
  write_text(dir / "text.mat", "t,a\n0,1\n");  // a CSV named .mat
  EXPECT_EQ(error_of([&] { read_source(dir / "text.mat", ok); }), (dir / "text.mat").string() + ": cannot read it as a MATLAB file (v5, v7 or v7.3)");
}

TEST(Importers, ImportingAMatlabFileSaysWhatItReadOrWritesNothing) {
  TempDir dir;
  write_nav_mat(dir / "lab.mat", MAT_FT_MAT73);
  write_text(dir / "ok.yaml", nav_mat_map());
  const auto out = dir / "log.csv";
  auto r = colibri::testing::run_colibri("import " + (dir / "lab.mat").string() + " --map " + (dir / "ok.yaml").string() + " --out " + out.string(),
                                         dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("101 rows of " + (dir / "lab.mat").string() + ", 0.000-2.000 s at 50.0 Hz", 0), 0u) << r.out;
  EXPECT_EQ(read_log(out).rows.size(), 101u);
  std::filesystem::remove(out);
  std::string text = nav_mat_map();
  text.replace(text.find("lab.pitch"), 9, "lab.roll");
  write_text(dir / "bad.yaml", text);
  r = colibri::testing::run_colibri("import " + (dir / "lab.mat").string() + " --map " + (dir / "bad.yaml").string() + " --out " + out.string(),
                                    dir.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("lab.mat: lab has no field 'roll' ("), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Importers, LinesUpTwoClocksByAltitude) {
  auto height = [](double t) { return t < 2.0 ? 0.0 : 0.8 * (1.0 - std::exp(-(t - 2.0))) + 0.03 * std::sin(2.1 * t); };
  FlightLog log;
  log.source = "log.csv";
  for (int i = 0; i < 2000; ++i) {
    LogRow r;
    r.t = 0.005 * i;
    r.nav.z = height(r.t);
    log.rows.push_back(r);
  }
  Mapped truth;
  truth.source = "truth.csv";
  std::vector<double> z, zero;
  for (int i = 0; i < 1100; ++i) {
    const double tt = -1.0 + 0.0083 * i;
    truth.t.push_back(tt);
    z.push_back(height(tt + 0.237));
    zero.push_back(0.0);
  }
  for (const char* n : {"gt_x", "gt_y", "gt_yaw", "gt_vx", "gt_vy", "gt_vz", "gt_yawrate"}) truth.values.emplace_back(n, zero);
  truth.values.emplace_back("gt_z", z);
  const Alignment a = align_altitude(log, truth, 2.0, 0.9);
  EXPECT_NEAR(a.offset_s, 0.237, 0.0015);
  EXPECT_GT(a.correlation, 0.999);
  const FlightLog joined = add_truth(log, truth, a.offset_s);
  EXPECT_NEAR(joined.rows[1000].gt(kZ), joined.rows[1000].nav.z, 0.005);
  // Rows past the truth's span have none.
  EXPECT_FALSE(joined.rows.back().has_gt);

  // A truth of something else does not line up.
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = std::sin(37.0 * truth.t[i]) * std::cos(5.3 * truth.t[i]);
  truth.values.back().second = z;
  EXPECT_NE(error_of([&] { align_altitude(log, truth, 2.0, 0.9); }).find("log.csv and truth.csv: the altitudes do not line up"),
            std::string::npos);
}

// The shipped maps on the real fixtures (../shared/fixtures/ardrone).
std::filesystem::path map_path(const char* name) { return std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets/maps" / name; }

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  const double n = static_cast<double>(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) sa += a[i], sb += b[i], saa += a[i] * a[i], sbb += b[i] * b[i], sab += a[i] * b[i];
  return (sab - sa * sb / n) / std::sqrt((saa - sa * sa / n) * (sbb - sb * sb / n));
}

TEST(Importers, RealPulseRunsInColibrisSigns) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real pulse runs are not here";
  const TableMap map = read_map(map_path("neroufv_pulse.yaml"), TableMap::Role::kLog);
  // Each run's command against what it produces about 0.5 s later: for pitch and roll the
  // acceleration (the velocity's change from 0.3 to 0.7 s later), for gaz and yaw the rate. Positive
  // in colibri's signs, whatever the wire's were.
  for (const auto& entry : std::filesystem::directory_iterator(fx / "pulses")) {
    const std::string name = entry.path().filename().string();
    const FlightLog log = to_log(apply_map(read_table(entry.path()), map));
    ASSERT_GT(log.rows.size(), 300u) << name;
    const int axis = name.find("pitch") != std::string::npos ? 0 : name.find("roll") != std::string::npos ? 1
                     : name.find("gaz") != std::string::npos                                         ? 2
                                                                                                      : 3;
    std::vector<double> u, resp;
    auto row_at = [&](double t) -> const LogRow& {
      std::size_t j = 0;
      while (j + 1 < log.rows.size() && log.rows[j].t < t) ++j;
      return log.rows[j];
    };
    for (std::size_t i = 0; log.rows[i].t + 0.7 < log.rows.back().t; ++i) {
      const double t = log.rows[i].t;
      const LogRow &a = row_at(t + 0.3), &b = row_at(t + 0.5), &c = row_at(t + 0.7);
      double y = 0.0;
      if (axis == 0) y = (c.nav.vx_b - a.nav.vx_b) / (c.t - a.t);
      if (axis == 1) y = (c.nav.vy_b - a.nav.vy_b) / (c.t - a.t);
      if (axis == 2) y = b.gt(kZDot);
      if (axis == 3) y = b.gt(kPsiDot);
      u.push_back(log.rows[i].u(axis));
      resp.push_back(y);
    }
    EXPECT_GT(correlation(u, resp), 0.6) << name;  // 0.77-0.88
  }
}

TEST(Importers, RealHoverFlightsLineUpWithTheirMotionCapture) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the real hover flights are not here";
  struct Case {
    const char* flight;
    const char* nav_map;
    const char* truth_map;
    double offset_lo, offset_hi;
  };
  for (const Case& c : {Case{"expData7_24_8", "tudcor_navdata_mm.yaml", "tudcor_optitrack_7_24_8.yaml", 0.06, 0.09},
                        Case{"expData10_29_25", "tudcor_navdata_m.yaml", "tudcor_optitrack.yaml", 0.08, 0.11}}) {
    const std::string f = c.flight;
    const FlightLog log = to_log(apply_map(read_table(fx / "flights" / (f + "_ardrone_navdata.csv")),
                                           read_map(map_path(c.nav_map), TableMap::Role::kLog)));
    const Mapped truth = apply_map(read_table(fx / "flights" / (f + "_optitrack.csv")),
                                   read_map(map_path(c.truth_map), TableMap::Role::kTruth));
    const Alignment a = align_altitude(log, truth, 10.0, 0.9);
    EXPECT_GT(a.offset_s, c.offset_lo) << f;
    EXPECT_LT(a.offset_s, c.offset_hi) << f;
    EXPECT_GT(a.correlation, 0.99) << f;
    // In hover, the navdata's body velocities follow motion capture's turned into the body frame
    // by its heading: the maps' frames agree.
    const FlightLog joined = add_truth(log, truth, a.offset_s);
    std::vector<double> nav_x, nav_y, gt_x, gt_y;
    for (const LogRow& r : joined.rows) {
      if (!r.has_gt || r.gt(kZ) < 0.4) continue;
      const double c0 = std::cos(r.gt(kPsi)), s0 = std::sin(r.gt(kPsi));
      nav_x.push_back(r.nav.vx_b), nav_y.push_back(r.nav.vy_b);
      gt_x.push_back(c0 * r.gt(kXDot) + s0 * r.gt(kYDot)), gt_y.push_back(-s0 * r.gt(kXDot) + c0 * r.gt(kYDot));
    }
    EXPECT_GT(correlation(nav_x, gt_x), 0.5) << f;
    EXPECT_GT(correlation(nav_y, gt_y), 0.6) << f;
  }
}

}  // namespace
}  // namespace colibri::importers
