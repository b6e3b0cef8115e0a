// Parameter file version 1: defaults, exact round trip, strict errors, atomic writes, and the
// default camera against the ardrone_autonomy calibration it comes from.
#include <gtest/gtest.h>

#include <algorithm>

#include <sys/stat.h>

#include <yaml-cpp/yaml.h>

#include "colibri/core/camera_info.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;
using colibri::testing::write_text;

// The whole default file, the simulator's section included.
Params defaults() { return sim::with_default_sim(default_params()); }

// A file read as every command reads one: the simulator's section read too.
Params read_whole(const std::filesystem::path& path) {
  Params p = read_params(path);
  if (p.sim) (void)sim::sim_params(p, "the test");
  return p;
}

// A ROS camera_info file as camera_calibration writes one.
std::string camera_info(const std::string& model = "plumb_bob", const std::string& k = "[600.5, 0, 320.25, 0, 601.75, 180.125, 0, 0, 1]",
                        const std::string& d = "[-0.5, 0.25, 0.001, -0.002, 0.0001]") {
  return "image_width: 640\nimage_height: 360\ncamera_name: front\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: " + k +
         "\ndistortion_model: " + model + "\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: " + d +
         "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
         "  data: [500, 0, 320, 0, 0, 500, 180, 0, 0, 0, 1, 0]\n";
}

void expect_intrinsics(const CameraParams& c, const std::array<double, 9>& want) {
  const double got[9] = {c.fx, c.fy, c.cx, c.cy, c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]};
  for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(got[i], want[i], 1e-9) << "value " << i;
}

TEST(Files, AnImportTellsItsFileByTheExtensionInAnyCase) {
  EXPECT_TRUE(has_extension("lab/run.MAT", ".mat"));
  EXPECT_TRUE(has_extension("flight.bag", ".bag"));
  EXPECT_FALSE(has_extension("flight.bag.csv", ".bag"));
  EXPECT_FALSE(has_extension("matlab", ".mat"));
  EXPECT_FALSE(has_extension("run.mat5", ".mat"));
}

TEST(CameraInfo, ARosCalibrationReadsIntoTheCameraSectionAndBackTo1e9) {
  TempDir dir;
  write_text(dir / "cam.yaml", camera_info());
  Params p = default_params();
  p.camera->t_b_c = Vec3(0.2, 0.0, 0.05);
  const CameraParams c = read_camera_info(dir / "cam.yaml", *p.camera);
  const std::array<double, 9> want{600.5, 601.75, 320.25, 180.125, -0.5, 0.25, 0.001, -0.002, 0.0001};
  expect_intrinsics(c, want);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 360);
  EXPECT_EQ(c.t_b_c, Vec3(0.2, 0.0, 0.05));  // where the camera sits is the parameter file's
  p.camera = c;
  write_params(dir / "p.yaml", p);
  expect_intrinsics(*read_params(dir / "p.yaml").camera, want);
}

TEST(CameraInfo, TheTwoSharedArdroneCalibrations) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "no ../shared/fixtures/ardrone: the shared calibrations are not here";
  TempDir dir;
  const CameraParams base = *default_params().camera;
  const std::pair<const char*, std::array<double, 9>> cases[] = {
      {"ardrone_autonomy_front.yaml",
       {569.883158064802, 568.007065238522, 331.403348466206, 135.879365106014, -0.526629354780687, 0.274357114262035,
        0.0211426202132638, -0.0063942451330052, 0}},
      {"tum_ardrone2_front.yml", {561.999146, 561.782697, 307.433982, 190.144373, -0.50758, 0.24911, 0.000579, 0.000996, 0}}};
  for (const auto& [name, want] : cases) {
    Params p = default_params();
    p.camera = read_camera_info(fx / "camera" / name, base);
    expect_intrinsics(*p.camera, want);
    write_params(dir / "p.yaml", p);
    expect_intrinsics(*read_params(dir / "p.yaml").camera, want);
  }
}

TEST(CameraInfo, AnotherModelASkewAWrongSizeOrAMisspeltKeyNameThePlace) {
  TempDir dir;
  const std::string f = (dir / "bad.yaml").string();
  auto error_of = [&](const std::string& text) {
    write_text(dir / "bad.yaml", text);
    try {
      read_camera_info(dir / "bad.yaml", *default_params().camera);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of(camera_info("rational_polynomial")),
            f + ":8: distortion_model: \"rational_polynomial\": only plumb_bob (k1, k2, p1, p2, k3) is read");
  EXPECT_EQ(error_of(camera_info("plumb_bob", "[600, 0.5, 320, 0, 600, 180, 0, 0, 1]")),
            f + ":5: camera_matrix: expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)");
  EXPECT_EQ(error_of(camera_info("plumb_bob", "[600, 0, 320, 0, 600, 180, 0, 0, 1]", "[-0.5, 0.25, 0, 0]")),
            f + ":12: distortion_coefficients.data: expected a list of 5 numbers");
  std::string misspelt = camera_info();
  misspelt.replace(misspelt.find("camera_matrix"), 13, "camera_matrx");
  EXPECT_NE(error_of(misspelt).find("camera_matrx"), std::string::npos) << error_of(misspelt);
}

TEST(Params, DefaultsRoundTripExactly) {
  Params p = defaults();
  p.meta.created = "2026-01-01T00:00:00Z";
  p.meta.inputs.push_back({"flight.csv", std::string(64, 'a')});
  p.meta.figures.emplace_back("fit_vx", 97.25);
  p.meta.warnings = {"written with --force: the z fit on the training logs is -196 %", "a: b"};
  sim::SimParams s = sim::default_sim_params();
  s.pushes.push_back(Push{12.5, Vec3(0.5, 0, 0)});
  s.wind.steps = {{10.0, Vec2(0.5, 0.0)}, {25.5, Vec2(0.0, -0.25)}};
  s.camera.occluder_w = {Vec3(1, -0.2, 0.8), Vec3(1, 0.2, 0.8), Vec3(1, 0.2, 1.4), Vec3(1, -0.2, 1.4)};
  sim::set_sim_params(p, s);
  const std::string text = emit_params(p);
  const Params q = parse_params(text, "mem.yaml");
  EXPECT_EQ(emit_params(q), text);
  EXPECT_EQ(q.model->K, p.model->K);
  EXPECT_EQ(q.marker->yaw_w, p.marker->yaw_w);  // pi survives the text exactly
  const sim::SimParams qs = sim::sim_params(q, "the test");
  EXPECT_EQ(qs.ardrone.euler_angle_max, s.ardrone.euler_angle_max);
  ASSERT_EQ(q.meta.figures.size(), 1u);
  EXPECT_EQ(q.meta.figures[0].second, 97.25);
  EXPECT_EQ(q.meta.warnings, p.meta.warnings);
  EXPECT_EQ(emit_params(default_params()).find("warnings"), std::string::npos);  // none, no key
  ASSERT_EQ(qs.pushes.size(), 1u);
  EXPECT_EQ(qs.pushes[0].dv_w(0), 0.5);
  EXPECT_EQ(qs.camera.occluder_w[2], Vec3(1, 0.2, 1.4));
  ASSERT_EQ(qs.wind.steps.size(), 2u);
  EXPECT_EQ(qs.wind.steps[1].t, 25.5);
  EXPECT_EQ(qs.wind.steps[1].dw_w, Vec2(0.0, -0.25));
  EXPECT_EQ(emit_params(default_params()).find("steps"), std::string::npos);  // none, no key
  // the filter's extra states: no key while all are off, each value exact when one is on
  EXPECT_EQ(text.find("states:"), std::string::npos);
  Params with_states = p;
  with_states.filter->velocity_bias = 0.009;
  with_states.filter->altitude_offset_time = 12.5;
  with_states.filter->disturbance_z_time = 0.6;
  const std::string states_text = emit_params(with_states);
  const Params qst = parse_params(states_text, "mem.yaml");
  EXPECT_EQ(emit_params(qst), states_text);
  EXPECT_EQ(qst.filter->velocity_bias, 0.009);
  EXPECT_EQ(qst.filter->velocity_bias_time, 60.0);
  EXPECT_EQ(qst.filter->altitude_offset_time, 12.5);
  EXPECT_EQ(qst.filter->disturbance_z_time, 0.6);
  EXPECT_EQ(qst.filter->disturbance_xy, 0.0);
  EXPECT_TRUE(qst.filter->planar_states());
  EXPECT_FALSE(qst.filter->vertical_states());
  // wind steps out of order, or misspelt, are named
  const std::string second = "{t: 25.5, dw_w: [0, -0.25]}", key = "    steps:";
  ASSERT_NE(text.find(second), std::string::npos) << text;
  std::string backwards = text;
  backwards.replace(backwards.find(second), second.size(), "{t: 5, dw_w: [0, -0.25]}");
  EXPECT_THROW(
      {
        try {
          sim::sim_params(parse_params(backwards, "mem.yaml"), "the test");
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("wind.steps[1].t"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  std::string misspelt = text;
  misspelt.replace(misspelt.find(key), key.size(), "    stesp:");
  EXPECT_THROW(sim::sim_params(parse_params(misspelt, "mem.yaml"), "the test"), InputError);
}

TEST(Params, ThePaperModelIsThePaperGroupsConstants) {
  ModelGains<double> k;
  k << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  EXPECT_EQ(paper_model().K, k);
  EXPECT_EQ(paper_model().delay_s, Vec4::Zero());
}

// The default model is the default drone as datasets/make.sh identified it, to the last digit.
TEST(Params, TheDefaultModelIsTheShippedIdentifiedOne) {
  const Params shipped = read_params(std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets/ardrone_model.yaml");
  const ModelParams d = *default_params().model;
  EXPECT_EQ(d.K, shipped.model->K);
  EXPECT_EQ(d.delay_s, shipped.model->delay_s);
  ASSERT_TRUE(d.sigma_K && shipped.model->sigma_K);
  EXPECT_EQ(*d.sigma_K, *shipped.model->sigma_K);
  // Every other section is the defaults' too: a flight without --params is the flight with the file.
  Params a = defaults(), b = shipped;
  a.meta = MetaParams{};
  b.meta = MetaParams{};
  EXPECT_EQ(emit_params(a), emit_params(b));
  // Each constant within 15 % of the paper's group's (the paper preset's purpose).
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(d.K(i) / paper_model().K(i), 1.0, 0.15) << "K" << i + 1;
  EXPECT_EQ(sim::default_sim_params().ardrone.preset, "paper");
}

TEST(Params, APresetFileHoldsWhatDiffersFromThePreset) {
  Params p = defaults();
  std::string text = emit_params(p);
  EXPECT_NE(text.find("  ardrone:\n    preset: paper"), std::string::npos);
  EXPECT_EQ(text.find("euler_angle_max"), std::string::npos);
  sim::SimParams s = sim::default_sim_params();
  s.ardrone.euler_angle_max = 0.4;
  sim::set_sim_params(p, s);
  text = emit_params(p);
  EXPECT_NE(text.find("    euler_angle_max: 0.4"), std::string::npos) << text;
  const sim::SimParams q = sim::sim_params(parse_params(text, "mem.yaml"), "the test");
  EXPECT_EQ(q.ardrone.euler_angle_max, 0.4);
  EXPECT_EQ(q.ardrone.control_vz_max, sim::ardrone_preset("paper")->control_vz_max);
  // Another preset, and no preset (every key).
  const auto at = text.find("preset: paper");
  text.replace(at, 13, "preset: indoor");
  const sim::SimParams indoor = sim::sim_params(parse_params(text, "mem.yaml"), "the test");
  EXPECT_NEAR(indoor.ardrone.control_vz_max, 0.7, 1e-12);
  EXPECT_EQ(indoor.ardrone.euler_angle_max, 0.4);
  s.ardrone.preset.clear();
  sim::set_sim_params(p, s);
  const std::string full = emit_params(p);
  EXPECT_NE(full.find("    control_vz_max: 0.92  # m/s"), std::string::npos) << full;
  EXPECT_EQ(sim::sim_params(parse_params(full, "mem.yaml"), "the test").ardrone.lateral_tilt_ratio, s.ardrone.lateral_tilt_ratio);
}

// Core carries the simulator's section without reading it: as written, comments and all, and the
// simulator reads it with the lines of the file it came from.
TEST(Params, TheSimulatorsSectionIsCarriedAsWrittenAndReadWithItsLines) {
  std::string text = emit_params(defaults());
  const auto at = text.find("    rate: 200");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "    # the bench supply's navdata\n");
  const std::string hand = text + "# a comment at the end\n\n";
  const Params p = parse_params(hand, "hand.yaml");
  ASSERT_TRUE(p.sim.has_value());
  EXPECT_EQ(emit_params(p), text);  // the comment kept; the blank and column-0 lines at the end not
  EXPECT_EQ(p.sim->first_line, static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(text.find("\nsim:")) + 1, '\n')) + 1);
  // A bad value in it: the core reader lets it by, the simulator names its line in hand.yaml.
  std::string bad = text;
  bad.replace(bad.find("    rate: 200"), 13, "    rate: -5");
  const int line = static_cast<int>(std::count(bad.begin(), bad.begin() + static_cast<std::ptrdiff_t>(bad.find("    rate: -5")), '\n')) + 1;
  const Params q = parse_params(bad, "hand.yaml");
  try {
    (void)sim::sim_params(q, "the test");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "hand.yaml:" + std::to_string(line) + ": sim.navdata.rate: must be in (0, 2000] Hz, got -5");
  }
  // Missing: named with who needs it.
  Params none = q;
  none.sim.reset();
  try {
    (void)sim::sim_params(none, "simulate");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "hand.yaml: section 'sim' is missing (needed by simulate)");
  }
  // A file in flow style cannot be carried line by line: refused, not mangled.
  EXPECT_THROW(parse_params("{meta: {schema: colibri-params/1}, sim: {step: 0.005}}", "flow.yaml"), InputError);
  // Nor a section that is an alias of another's anchor: alone, its text means nothing.
  try {
    parse_params("meta: {schema: colibri-params/1, command: &c x}\nsim: *c\n", "alias.yaml");
    FAIL() << "an alias carried as text";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "alias.yaml:2: sim: write the file in block style, each top-level key at the start of its own line");
  }
}

TEST(Params, SectionsAreOptionalButCommandsNameTheMissingOne) {
  const Params p = parse_params("meta:\n  schema: colibri-params/1\n", "only_meta.yaml");
  EXPECT_FALSE(p.model.has_value());
  try {
    require_section(p.model, p, "model", "simulate --plant linear");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "only_meta.yaml: section 'model' is missing (needed by simulate --plant linear)");
  }
}

TEST(Params, WriteIsAtomicAndLeavesNoTemporaryFile) {
  TempDir dir;
  const auto path = dir / "p.yaml";
  write_params(path, default_params());
  const std::string first = read_text(path);
  Params p2 = default_params();
  p2.model->K(0) = 9.0;
  write_params(path, p2);
  EXPECT_NE(read_text(path), first);
  EXPECT_EQ(read_params(path).model->K(0), 9.0);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
  // A write that cannot complete leaves the previous file as it was.
  EXPECT_THROW(write_params(dir / "missing_dir" / "p.yaml", p2), InputError);
  EXPECT_EQ(read_params(path).model->K(0), 9.0);
}

struct BadParams {
  const char* name;
  std::string edit_from;  // replaced in the default file's text
  std::string edit_to;
  std::string expect;     // must appear in the message
};

class MalformedParams : public ::testing::TestWithParam<BadParams> {};

TEST_P(MalformedParams, GivesAnErrorNamingTheKeyPath) {
  TempDir dir;
  Params d = defaults();
  d.meta.created = "2026-01-01T00:00:00Z";
  std::string text = emit_params(d);
  const auto& c = GetParam();
  const auto at = text.find(c.edit_from);
  ASSERT_NE(at, std::string::npos) << c.edit_from;
  // "key: " stands for the key and its whole value (the default model's digits change when the
  // default drone is identified again).
  std::size_t len = c.edit_from.size();
  if (c.edit_from.ends_with(": ")) len = std::min(text.find("  #", at), text.find('\n', at)) - at;
  text.replace(at, len, c.edit_to);
  write_text(dir / "bad.yaml", text);
  try {
    read_whole(dir / "bad.yaml");
    FAIL() << "no error for " << c.name;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml:"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "message: " << msg;
    const auto colon = msg.find("bad.yaml:") + 9;
    EXPECT_TRUE(colon < msg.size() && std::isdigit(static_cast<unsigned char>(msg[colon])) &&
                msg.find(": ", colon) != std::string::npos)
        << "names the line: " << msg;
    // A command given the file exits with status 2, says the same in one line, and writes nothing.
    const auto out = dir / "flight.csv";
    const auto r = colibri::testing::run_colibri(
        "simulate excite --duration 1 --params " + (dir / "bad.yaml").string() + " --out " + out.string(), dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err, "colibri: " + msg + "\n");
    EXPECT_FALSE(std::filesystem::exists(out));
    EXPECT_FALSE(std::filesystem::exists(out.string() + ".partial"));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MalformedParams,
    ::testing::Values(
        BadParams{"negative_K", "K3: ", "K3: -6.74", "model.K3: must be > 0, got -6.74"},
        BadParams{"zero_K", "K8: ", "K8: 0", "model.K8: must be > 0"},
        BadParams{"unknown_key", "K1: ", "K1: 4.92\n  K9: 1", "model.K9: unknown key"},
        BadParams{"misspelled_key", "kp: {x: 4,", "kpp: {x: 4,", "controller.kpp: unknown key (a misspelling of 'kp'?)"},
        BadParams{"zero_walk_is_none", "position_walk: 0.03", "position_walk: -0.01", "filter.position_walk: must be >= 0, got -0.01"},
        BadParams{"missing_key", "K5: ", "", "model.K5: missing key"},
        BadParams{"wrong_type", "K2: ", "K2: fast", "model.K2: expected a number, got \"fast\""},
        BadParams{"not_finite", "K4: ", "K4: .nan", "model.K4: value is not finite"},
        BadParams{"negative_std", "vx: 0.05  # m/s, body frame", "vx: -0.05", "filter.measurement.vx: must be > 0"},
        BadParams{"negative_state", "vis_yaw: 0.05  # rad, heading from the mark's pose",
                  "vis_yaw: 0.05\n  states:\n    velocity_bias: -0.01", "filter.states.velocity_bias: must be >= 0, got -0.01"},
        BadParams{"zero_state_time", "vis_yaw: 0.05  # rad, heading from the mark's pose",
                  "vis_yaw: 0.05\n  states: {altitude_offset: 0.01, altitude_offset_time: 0}",
                  "filter.states.altitude_offset_time: must be > 0"},
        BadParams{"negative_decay_time", "vis_yaw: 0.05  # rad, heading from the mark's pose",
                  "vis_yaw: 0.05\n  states: {disturbance_z: 10, disturbance_z_time: -0.5}",
                  "filter.states.disturbance_z_time: must be >= 0, got -0.5"},
        BadParams{"misspelt_state", "vis_yaw: 0.05  # rad, heading from the mark's pose",
                  "vis_yaw: 0.05\n  states: {velocity_biass: 0.01}", "filter.states.velocity_biass: unknown key"},
        BadParams{"negative_gain", "kp: {x: 4,", "kp: {x: -4,", "controller.kp.x: must be > 0"},
        BadParams{"delay_too_long", "delay_z: ", "delay_z: 2", "model.delay_z: must be in [0, 1] s"},
        BadParams{"short_list", "distortion: [", "distortion: [0.1, 0.2]\n  old_distortion: [", "camera.distortion: expected a list of 5 numbers"},
        BadParams{"bad_schema", "schema: colibri-params/1", "schema: colibri-params/9", "meta.schema: unsupported schema"},
        BadParams{"unknown_section", "model:", "modle:\n  x: 1\nmodel:", "modle: unknown key"},
        BadParams{"yaml_syntax", "K1: ", "K1: [4.92", "YAML syntax error"},
        BadParams{"probability", "loss_probability: 0.005", "loss_probability: 1.5",
                  "sim.navdata.loss_probability: must be in [0, 1)"},
        BadParams{"hue_range", "hsv_low: [3, 100, 80]", "hsv_low: [200, 100, 80]", "hue must be in [0, 180]"},
        BadParams{"bad_sha", "inputs:\n    []", "inputs:\n    - {path: a.csv, sha256: xyz}", "meta.inputs[0].sha256"},
        BadParams{"map_expected", "controller:\n", "controller: 3\nx:\n", "controller: expected a mapping"},
        BadParams{"unknown_preset", "preset: paper", "preset: outdoor", "sim.ardrone.preset: unknown preset \"outdoor\""},
        BadParams{"tilt_ratio", "preset: paper", "preset: paper\n    lateral_tilt_ratio: 3",
                  "sim.ardrone.lateral_tilt_ratio: must be in [0.5, 2]"},
        BadParams{"occluder_count", "occluder:\n      []", "occluder:\n      - [1, 2, 3]",
                  "sim.camera.occluder: expected [] or a list of 4 corners"}),
    [](const ::testing::TestParamInfo<BadParams>& i) { return std::string(i.param.name); });

TEST(Params, AWrittenFileGetsTheModeTheUmaskGives) {
  // GIVEN a umask of 027 (mkstemp's own 0600 would hide the file from the group)
  TempDir dir;
  const mode_t old = ::umask(027);
  // WHEN a parameter file is written
  write_params(dir / "p.yaml", default_params());
  ::umask(old);
  // THEN it is readable by the owner and the group, as any new file would be
  const auto perms = std::filesystem::status(dir / "p.yaml").permissions();
  EXPECT_EQ(perms, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write | std::filesystem::perms::group_read);
}

TEST(Params, EmptyAndMissingFilesAreErrors) {
  TempDir dir;
  write_text(dir / "empty.yaml", "");
  EXPECT_THROW(read_params(dir / "empty.yaml"), InputError);
  EXPECT_THROW(read_params(dir / "absent.yaml"), InputError);
  write_text(dir / "nometa.yaml", "model:\n  K1: 1\n");
  try {
    read_params(dir / "nometa.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing section 'meta'"), std::string::npos) << e.what();
  }
}

TEST(Params, DefaultCameraIsTheArdroneAutonomyFrontCalibration) {
  const auto dir = colibri::testing::fixtures_dir();
  if (dir.empty()) GTEST_SKIP() << "fixtures not found at " << COLIBRI_FIXTURES_DIR << "; real-calibration check skipped";
  const YAML::Node n = YAML::LoadFile((dir / "camera" / "ardrone_autonomy_front.yaml").string());
  const CameraParams c = *default_params().camera;
  EXPECT_EQ(n["image_width"].as<int>(), c.width);
  EXPECT_EQ(n["image_height"].as<int>(), c.height);
  const YAML::Node k = n["camera_matrix"]["data"];
  EXPECT_NEAR(k[0].as<double>(), c.fx, 1e-9);
  EXPECT_NEAR(k[2].as<double>(), c.cx, 1e-9);
  EXPECT_NEAR(k[4].as<double>(), c.fy, 1e-9);
  EXPECT_NEAR(k[5].as<double>(), c.cy, 1e-9);
  const YAML::Node d = n["distortion_coefficients"]["data"];
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(d[i].as<double>(), c.distortion[i], 1e-12) << "coefficient " << i;
  EXPECT_EQ(n["distortion_model"].as<std::string>(), "plumb_bob");
}

}  // namespace
}  // namespace colibri
