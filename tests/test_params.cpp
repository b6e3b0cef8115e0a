// Parameter file version 1: defaults, exact round trip, strict errors, atomic writes, and the
// default camera against the ardrone_autonomy calibration it comes from.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <yaml-cpp/yaml.h>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;
using colibri::testing::write_text;

TEST(Params, DefaultsRoundTripExactly) {
  Params p = default_params();
  p.meta.created = "2026-01-01T00:00:00Z";
  p.meta.inputs.push_back({"flight.csv", std::string(64, 'a')});
  p.meta.figures.emplace_back("fit_vx", 97.25);
  p.meta.warnings = {"written with --force: the z fit on the training logs is -196 %", "a: b"};
  p.sim->pushes.push_back(Push{12.5, Vec3(0.5, 0, 0)});
  p.sim->camera.occluder_w = {Vec3(1, -0.2, 0.8), Vec3(1, 0.2, 0.8), Vec3(1, 0.2, 1.4), Vec3(1, -0.2, 1.4)};
  const std::string text = emit_params(p);
  const Params q = parse_params(text, "mem.yaml");
  EXPECT_EQ(emit_params(q), text);
  EXPECT_EQ(q.model->K, p.model->K);
  EXPECT_EQ(q.marker->yaw_w, p.marker->yaw_w);  // pi survives the text exactly
  EXPECT_EQ(q.sim->ardrone.euler_angle_max, p.sim->ardrone.euler_angle_max);
  ASSERT_EQ(q.meta.figures.size(), 1u);
  EXPECT_EQ(q.meta.figures[0].second, 97.25);
  EXPECT_EQ(q.meta.warnings, p.meta.warnings);
  EXPECT_EQ(emit_params(default_params()).find("warnings"), std::string::npos);  // none, no key
  ASSERT_EQ(q.sim->pushes.size(), 1u);
  EXPECT_EQ(q.sim->pushes[0].dv_w(0), 0.5);
}

TEST(Params, DefaultModelIsThePaperGroupsConstants) {
  const Params p = default_params();
  ModelGains<double> k;
  k << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  EXPECT_EQ(p.model->K, k);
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
  Params d = default_params();
  d.meta.created = "2026-01-01T00:00:00Z";
  std::string text = emit_params(d);
  const auto& c = GetParam();
  const auto at = text.find(c.edit_from);
  ASSERT_NE(at, std::string::npos) << c.edit_from;
  text.replace(at, c.edit_from.size(), c.edit_to);
  write_text(dir / "bad.yaml", text);
  try {
    read_params(dir / "bad.yaml");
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
        BadParams{"negative_K", "K3: 6.23", "K3: -6.23", "model.K3: must be > 0, got -6.23"},
        BadParams{"zero_K", "K8: 1.52", "K8: 0", "model.K8: must be > 0"},
        BadParams{"unknown_key", "K1: 4.72", "K1: 4.72\n  K9: 1", "model.K9: unknown key"},
        BadParams{"misspelled_key", "kp: {x: 4,", "kpp: {x: 4,", "controller.kpp: unknown key (a misspelling of 'kp'?)"},
        BadParams{"zero_walk_is_none", "position_walk: 0.03", "position_walk: -0.01", "filter.position_walk: must be >= 0, got -0.01"},
        BadParams{"missing_key", "  K5: 2.65  # m/s^2 per unit u_z\n", "", "model.K5: missing key"},
        BadParams{"wrong_type", "K2: 0.28", "K2: fast", "model.K2: expected a number, got \"fast\""},
        BadParams{"not_finite", "K4: 0.53", "K4: .nan", "model.K4: value is not finite"},
        BadParams{"negative_std", "vx: 0.05  # m/s, body frame", "vx: -0.05", "filter.measurement.vx: must be > 0"},
        BadParams{"negative_gain", "kp: {x: 4,", "kp: {x: -4,", "controller.kp.x: must be > 0"},
        BadParams{"delay_too_long", "delay_z: 0", "delay_z: 2", "model.delay_z: must be in [0, 1] s"},
        BadParams{"short_list", "distortion: [", "distortion: [0.1, 0.2]\n  old_distortion: [", "camera.distortion: expected a list of 5 numbers"},
        BadParams{"bad_schema", "schema: colibri-params/1", "schema: colibri-params/9", "meta.schema: unsupported schema"},
        BadParams{"unknown_section", "model:", "modle:\n  x: 1\nmodel:", "modle: unknown key"},
        BadParams{"yaml_syntax", "K1: 4.72", "K1: [4.72", "YAML syntax error"},
        BadParams{"probability", "loss_probability: 0.005", "loss_probability: 1.5",
                  "sim.navdata.loss_probability: must be in [0, 1)"},
        BadParams{"hue_range", "hsv_low: [3, 100, 80]", "hsv_low: [200, 100, 80]", "hue must be in [0, 180]"},
        BadParams{"bad_sha", "inputs:\n    []", "inputs:\n    - {path: a.csv, sha256: xyz}", "meta.inputs[0].sha256"},
        BadParams{"map_expected", "controller:\n", "controller: 3\nx:\n", "controller: expected a mapping"},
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
