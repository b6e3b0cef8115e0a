// The `colibri` executable: exit statuses, one-line errors, and no half-written outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "colibri/apps/cli.hpp"
#include "colibri/core/flight_log.hpp"
#include "test_helpers.hpp"

namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;
using colibri::testing::write_text;

colibri::testing::CliResult run(const std::string& args, const TempDir& dir) {
  return colibri::testing::run_colibri(args, dir.path());
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(Cli, HelpAtEveryLevelExitsZero) {
  TempDir dir;
  for (const char* a : {"--help", "params --help", "params defaults --help", "params check --help", "log --help",
                        "log check --help", "simulate --help", "simulate excite --help", "simulate render --help", "vision --help", "vision marker --help", "vision locate --help", "ident --help", "report --help", "tune --help", "tune filter --help", "tune gains --help", "tune robustness --help",
                        "navdata --help", "navdata decode --help", "import --help", "emulate --help", "fly --help", "demo --help"}) {
    const auto r = run(a, dir);
    EXPECT_EQ(r.status, 0) << a;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << a;
  }
}

TEST(Cli, BadUsageExitsTwoWithOneLine) {
  TempDir dir;
  for (const char* a : {"", "fly-to-the-moon", "simulate excite", "simulate excite --out x.csv --duration abc",
                        "simulate excite --out x.csv --plant rocket", "params check", "simulate render --pose 1,2 --out a.png"}) {
    const auto r = run(a, dir);
    EXPECT_EQ(r.status, 2) << a;
    EXPECT_EQ(lines(r.err), 1) << a << ": " << r.err;
  }
}

TEST(Cli, MalformedLogExitsTwoNamingThePlace) {
  TempDir dir;
  write_text(dir / "bad.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0,0,0,0,0,0,1,0,0,zz\n");
  const auto r = run("log check " + (dir / "bad.csv").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.csv:2:11: column 'yaw': not a number"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
}

TEST(Cli, MalformedParamsExitTwoAndLeaveNoOutput) {
  TempDir dir;
  ASSERT_EQ(run("params defaults --out " + (dir / "p.yaml").string(), dir).status, 0);
  std::string text = read_text(dir / "p.yaml");
  text.replace(text.find("K2: 0.28"), 8, "K2: -1");
  write_text(dir / "bad.yaml", text);
  const auto out = dir / "flight.csv";
  const auto r = run("simulate excite --plant linear --duration 5 --out " + out.string() + " --params " +
                         (dir / "bad.yaml").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.yaml:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("model.K2: must be > 0"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out.string() + ".partial"));
}

TEST(Cli, OutputIntoAMissingDirectoryIsBadInput) {
  TempDir dir;
  const auto r = run("simulate excite --duration 1 --out " + (dir / "no" / "f.csv").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

TEST(Cli, ExciteWritesAValidLogAndParamsDefaultsReadBack) {
  TempDir dir;
  const auto out = dir / "f.csv";
  const auto r = run("simulate excite --plant ardrone --duration 3 --seed 3 --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("dead reckoning"), std::string::npos);
  const auto c = run("log check " + out.string(), dir);
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("groups: vis ref gt event"), std::string::npos) << c.out;
  // the required columns alone, and an event row: said, not left blank
  colibri::testing::write_text(dir / "bare.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw,event\n0,0,0,0,0,0,0,1,0,0,0,\n0.1,,,,,,,,,,,end\n");
  const auto b = run("log check " + (dir / "bare.csv").string(), dir);
  EXPECT_EQ(b.status, 0) << b.err;
  EXPECT_NE(b.out.find("1 rows, 0.000 s, 0.0 Hz mean, largest gap 0.000 s, 0 visual fixes, 1 event rows; optional groups: event\n"), std::string::npos) << b.out;
  colibri::testing::write_text(dir / "none.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0,0,0,0,0,0,1,0,0,0\n");
  EXPECT_NE(run("log check " + (dir / "none.csv").string(), dir).out.find("optional groups: none\n"), std::string::npos);
  ASSERT_EQ(run("params defaults --out " + (dir / "p.yaml").string(), dir).status, 0);
  const auto pc = run("params check " + (dir / "p.yaml").string(), dir);
  EXPECT_EQ(pc.status, 0) << pc.err;
  EXPECT_NE(pc.out.find("sections: model filter controller camera marker sim meta"), std::string::npos) << pc.out;
}

TEST(Cli, RenderWritesAnImage) {
  TempDir dir;
  const auto r = run("simulate render --pose 0,0,1.2,0,0,0 --out " + (dir / "img.png").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("4 of 4 blobs in view"), std::string::npos) << r.out;
  EXPECT_GT(std::filesystem::file_size(dir / "img.png"), 1000u);
}

}  // namespace

namespace {

TEST(Datasets, RegenerateByteForByte) {
  // GIVEN the committed flights and the script that made them
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const std::string cmd = (src / "datasets" / "make.sh").string() + " " + COLIBRI_BINARY + " " + dir.path().string() +
                          " >" + (dir / "log.txt").string() + " 2>&1";
  // WHEN it runs again
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(dir / "log.txt");
  // THEN every flight and the identified parameter file come out identical
  int compared = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    if (e.path().extension() != ".csv" && e.path().extension() != ".yaml") continue;
    const auto committed = src / "datasets" / e.path().filename();
    ASSERT_TRUE(std::filesystem::exists(committed)) << committed << " is made by make.sh but not committed";
    EXPECT_TRUE(read_text(e.path()) == read_text(committed))
        << e.path().filename() << " differs from the committed file: run datasets/make.sh";
    ++compared;
  }
  EXPECT_EQ(compared, 4);
}

TEST(Docs, MarkerDrawingIsTheOneTheCommandDraws) {
  TempDir dir;
  const auto r = run("vision marker --out " + (dir / "m.svg").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  EXPECT_TRUE(read_text(dir / "m.svg") == read_text(src / "docs" / "marker.svg"))
      << "docs/marker.svg is stale: run colibri vision marker --out docs/marker.svg";
  EXPECT_NE(read_text(dir / "m.svg").find("width=\"380.00mm\" height=\"280.00mm\""), std::string::npos);
}

}  // namespace

namespace {

TEST(CliIdent, WritesTheModelWithProvenanceAndTheReport) {
  // GIVEN a shipped identification flight and a held-out one
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const auto train = src / "datasets" / "excite_ardrone_seed2_60s.csv";
  const auto valid = src / "datasets" / "excite_ardrone_demo15hz_seed3_120s.csv";
  const auto out = dir / "model.yaml";
  // WHEN ident runs with a report
  const auto r = run("ident " + train.string() + " --validate " + valid.string() + " --out " + out.string() +
                         " --report " + (dir / "rep").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // THEN the parameter file has the model, its uncertainties and the inputs' hashes
  const std::string yaml = read_text(out);
  EXPECT_NE(yaml.find("sigma: {K1:"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("sha256: "), std::string::npos);
  EXPECT_NE(yaml.find("fit_pct_validate_vx"), std::string::npos);
  EXPECT_EQ(run("params check " + out.string(), dir).status, 0);
  // the ardrone plant's firmware loop constants come out near their first-order values
  EXPECT_NE(r.out.find("axis  gain K"), std::string::npos) << r.out;
  for (const char* f : {"report.md", "fig2_vx.png", "fig2_vy.svg", "fig2_z.png", "fig2_yaw.svg"})
    EXPECT_TRUE(std::filesystem::exists(dir / "rep" / f)) << f;
}

TEST(CliIdent, AClosedLoopMissionThatHoldsItsHeadingIdentifiesAllButYaw) {
  // GIVEN the waypoint mission flown by the runtime in closed loop: it moves in x, y and z and
  // holds its heading, its yaw commands the hold loop's answers to the air's heading disturbance
  TempDir dir;
  const auto flight = dir / "waypoints.csv", out = dir / "model.yaml";
  ASSERT_EQ(run("simulate waypoints --out " + flight.string(), dir).status, 0);
  // WHEN identified with no --axes
  const auto r = run("ident " + flight.string() + " --out " + out.string(), dir);
  // THEN the file is written; yaw is skipped with one warning line that says why, and kept
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const std::regex skipped("not identified: ");
  EXPECT_EQ(std::distance(std::sregex_iterator(r.err.begin(), r.err.end(), skipped), std::sregex_iterator()), 1) << r.err;
  EXPECT_NE(r.err.find("warning: not identified: yaw, whose constants (K7, K8) and delay are kept"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("its fit is no result"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("warning: K8 "), std::string::npos) << r.err;  // the skipped fit's own warnings go with it
  const colibri::Params p = colibri::read_params(out), d = colibri::default_params();
  EXPECT_EQ(p.model->K(6), d.model->K(6));
  EXPECT_EQ(p.model->delay_s(3), d.model->delay_s(3));
  // and vx, vy and z come out near the simulated drone's identified model (closed-loop data bias
  // the fit: K3 low by about a tenth)
  for (int k : {0, 2})
    EXPECT_NEAR(p.model->K(k) / d.model->K(k), 1.0, 0.15) << "K" << k + 1;
  EXPECT_NEAR((p.model->K(4) / p.model->K(5)) / (d.model->K(4) / d.model->K(5)), 1.0, 0.1);
}

TEST(CliIdent, BadInputExitsTwoAndWritesNothing) {
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const auto log = src / "datasets" / "excite_ardrone_seed2_60s.csv";
  const auto out = dir / "model.yaml";
  write_text(dir / "bad.csv", "t,u_vx\n0,0\n");
  for (const std::string& args : {"ident " + (dir / "bad.csv").string() + " --out " + out.string(),
                                  "ident " + log.string() + " --loss square --out " + out.string(),
                                  "ident " + log.string() + " --window 0.01 --out " + out.string(),
                                  "ident " + log.string() + " --start nowhere --out " + out.string(),
                                  "ident " + log.string() + " --start params --out " + out.string(),
                                  "ident " + log.string() + " --noise-window 3 --out " + out.string(),
                                  "ident " + log.string() + " --disturbance --noise-window 30 --out " + out.string(),
                                  "ident " + log.string() + " --validate " + (dir / "none.csv").string() + " --out " + out.string()}) {
    const auto r = run(args, dir);
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

}  // namespace

namespace {

TEST(CliRuntime, SimulateAMissionThenReportIt) {
  // GIVEN the identified parameter file
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const auto params = (src / "datasets" / "ardrone_model.yaml").string();
  const auto log = dir / "circle.csv";
  // WHEN a short circle is flown with rendered images and reported
  auto r = run("simulate circle --params " + params + " --seed 3 --duration 8 --out " + log.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(" images, "), std::string::npos) << r.out;  // rendered, through the vision
  r = run("log check " + log.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("groups: vis est ref gt event"), std::string::npos) << r.out;
  r = run("report " + log.string() + " --out " + (dir / "rep").string() + " --skip 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // THEN the tables and every figure are there
  EXPECT_NE(r.out.find("RMSE, reference - truth"), std::string::npos) << r.out;
  EXPECT_NE(read_text(dir / "rep" / "report.md").find("| RMSE | "), std::string::npos);
  for (const char* f : {"axes.png", "axes.svg", "topview.png", "topview.svg", "estimation.png", "estimation.svg"})
    EXPECT_TRUE(std::filesystem::exists(dir / "rep" / f)) << f;
}

TEST(CliRuntime, BadMissionsAndLogsExitTwoNamingThePlace) {
  TempDir dir;
  write_text(dir / "m.yaml", "waypoints:\n  - {x: 0, y: 0, z: 1, dwell: 2}\n  - {x: 0, y: 0, zz: 1, dwell: 2}\n");
  const auto out = dir / "f.csv";
  auto r = run("simulate " + (dir / "m.yaml").string() + " --geometric --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("m.yaml:3: waypoints[1].zz: unknown key (a misspelling of 'z'?)"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = run("simulate nowhere --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("neither a builtin"), std::string::npos) << r.err;
  // bad flag values name the flag
  for (const auto& [args, needle] :
       std::vector<std::pair<std::string, std::string>>{{"simulate circle --geometric --delay-compensation some --out " + out.string(), "--delay-compensation: unknown value"},
                                                        {"simulate circle --geometric --vision-off 5,3 --out " + out.string(), "--vision-off: TO must be after FROM"},
                                                        {"simulate circle --geometric --out " + (dir / "no" / "f.csv").string(), "does not exist"}}) {
    r = run(args, dir);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
  // a log without the runtime's columns cannot be reported
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  r = run("report " + (src / "datasets" / "excite_ardrone_seed2_60s.csv").string() + " --out " + (dir / "rep").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("no est_* columns"), std::string::npos) << r.err;
  r = run("report " + (src / "datasets" / "excite_ardrone_seed2_60s.csv").string() + " --skip -1 --out " + (dir / "rep").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--skip must be >= 0"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "rep"));
}

TEST(CliRuntime, AnIdentificationFlightRefusesBadInputBeforeTakeOff) {
  TempDir dir;
  const std::string params = (std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets" / "ardrone_model.yaml").string();
  const auto out = dir / "excite.csv";
  const std::string fly = "fly excite --params " + params + " --drone 127.0.0.1 --port-base 29554 --out " + out.string();
  const std::string box = " --box -1.2,1.2,-1.2,1.2,0.3,2.2";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {fly, "fly excite: --box is required on a real drone; for the hold at (0, 0, 1.2) m in front of the mark, for "
                 "instance --box -1.2,1.2,-1.2,1.2,0.3,2.2"},
           {fly + box + " --amplitude 1.5", "--amplitude: must be in (0, 1], got 1.500"},
           {fly + box + " --amplitude 0", "--amplitude: must be in (0, 1], got 0.000"},
           {fly + box + " --duration 10", "--duration: an identification flight needs at least 20 s, got 10.0"},
           {fly + box + " --hold-gain 3", "--hold-gain: must be in (0, 2], got 3.000"},
           {"fly hover --params " + params + " --amplitude 0.3 --out " + out.string(), "--amplitude: only for `colibri fly excite`"},
           {"simulate excite --pilot runtime --duration 10 --out " + out.string(), "--duration: an identification flight needs at least 20 s"},
           {"simulate excite --pilot someone --out " + out.string(), "--pilot: unknown value \"someone\" (expected truth or runtime)"},
           {"simulate excite --hold-gain 0.5 --out " + out.string(), "--hold-gain: only with --pilot runtime"}}) {
    const auto r = run(args, dir);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

TEST(CliRuntime, AnIdentificationFlightSaysHowToIdentifyIt) {
  TempDir dir;
  const auto out = dir / "excite.csv";
  const auto r = run("simulate excite --pilot runtime --geometric --duration 20 --seed 2 --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // Held on the estimate: z and yaw by prediction error, on this very log.
  EXPECT_NE(r.out.find("identify it as a closed-loop flight: colibri ident " + out.string() + " --disturbance --out model.yaml"),
            std::string::npos)
      << r.out;
}

TEST(CliRuntime, VisionLocatePrintsJsonLinesAndAnnotates) {
  TempDir dir;
  ASSERT_EQ(run("simulate render --pose 0.3,-0.2,1.1,0.3,0.05,0.1 --out " + (dir / "a.png").string(), dir).status, 0);
  ASSERT_EQ(run("simulate render --pose 0,0,1.2,0,0,3 --out " + (dir / "b.png").string(), dir).status, 0);
  const auto r = run("vision locate " + (dir / "a.png").string() + " " + (dir / "b.png").string() +
                         " --attitude 0.3,0.05,0.1 --json --annotate " + (dir / "ann.png").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lines(r.out), 2);
  EXPECT_NE(r.out.find("\"ok\": true, \"x\": 0.29"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"ok\": false, \"x\": null, \"y\": null, \"z\": null, \"yaw\": null, \"reason\": \"found 0 orange blobs"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "ann_a.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "ann_b.png"));
  // A yaw half a radian from the image's: refused with --attitude; no yaw given, nothing checked
  const auto far = run("vision locate " + (dir / "a.png").string() + " --attitude 0.3,0.05,0.6 --json", dir);
  EXPECT_NE(far.out.find("\"ok\": false, \"x\": null, \"y\": null, \"z\": null, \"yaw\": null, \"reason\": \"no upright assignment "
                         "of 4 round orange blobs agrees with the navdata yaw within 0.22 rad"),
            std::string::npos)
      << far.out;
  ASSERT_EQ(run("simulate render --pose 0,0,1.2,0,0,0.25 --out " + (dir / "c.png").string(), dir).status, 0);
  const auto unknown = run("vision locate " + (dir / "c.png").string() + " --json", dir);  // level, yaw taken as 0
  EXPECT_NE(unknown.out.find("\"ok\": true"), std::string::npos) << unknown.out;
  const auto bad = run("vision locate " + (dir / "none.png").string(), dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
}

}  // namespace

namespace {

// The named figure `name` of a parameter file's meta, NaN when absent.
double meta_figure(const std::string& yaml, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(yaml, m, std::regex("\\n    " + name + ": ([-+0-9.eE]+)"))) return std::nan("");
  return std::stod(m[1].str());
}

TEST(CliTune, FilterTuningWritesTheCalibratedFilterAndItsInnovationsFigures) {
  // GIVEN a short simulated circle with ground truth
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const auto params = (src / "datasets" / "ardrone_model.yaml").string();
  const auto log = dir / "circle.csv";
  ASSERT_EQ(run("simulate circle --geometric --params " + params + " --seed 2 --duration 20 --out " + log.string(), dir).status, 0);
  // WHEN the filter is tuned by the truth objective, with only a few candidates
  const auto out = dir / "tuned.yaml";
  const auto r = run("tune filter " + log.string() + " --params " + params + " --max-evals 8 --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // THEN the scales are calibrated all the same: the navdata's mean NIS at its 4 dof, which the
  // defaults leave far below; the file says so, with the weight it was tuned with
  EXPECT_NE(r.out.find("z 1.00 of 1, yaw and velocity 3.00 of 3"), std::string::npos) << r.out;
  const std::string yaml = read_text(out);
  EXPECT_NEAR(meta_figure(yaml, "navdata_nis_mean_after"), 4.0, 0.05) << yaml;
  EXPECT_GT(meta_figure(yaml, "fix_nis_mean_after"), 0.0);
  EXPECT_DOUBLE_EQ(meta_figure(yaml, "consistency_weight"), 0.1);
  EXPECT_DOUBLE_EQ(meta_figure(yaml, "tune_evaluations"), 8.0);
  EXPECT_NE(r.out.find("in 8 candidates, 20 replays"), std::string::npos) << r.out;
}

TEST(CliTune, RobustnessExitsFourWhenACornerDoesNotHoldAndSaysHowMany) {
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  // GIVEN a stiff x loop that still tracks the circle on the model itself
  std::string yaml = read_text(src / "datasets" / "ardrone_model.yaml");
  const std::string kp = "  kp: {x: 4,", kd = "  kd: {x: 3.5,";
  ASSERT_NE(yaml.find(kp), std::string::npos);
  yaml.replace(yaml.find(kp), kp.size(), "  kp: {x: 7,");
  yaml.replace(yaml.find(kd), kd.size(), "  kd: {x: 4,");
  write_text(dir / "stiff.yaml", yaml);
  const auto r = run("tune robustness --params " + (dir / "stiff.yaml").string() +
                         " --plant linear --duration 12 --model-error 0.1,0.02 --out " + (dir / "corners.csv").string(),
                     dir);
  // THEN 128 of the corners lose it: exit 4, the last line says so
  EXPECT_EQ(r.status, 4) << r.out << r.err;
  // what costs most is K1 (x's authority) and the delay; the CSV holds the model and every corner
  EXPECT_NE(r.out.find("what each error costs (mean x+y+z RMSE with it high minus low): K1 +"), std::string::npos) << r.out;
  const std::string csv = read_text(dir / "corners.csv");
  EXPECT_EQ(lines(csv), 514) << csv.substr(0, 400);
  EXPECT_EQ(csv.rfind("corner,k1,k2,k3,k4,k5,k6,k7,k8,delay_s,rmse_x,rmse_y,rmse_z,rmse_yaw,stable,why\nnominal,1,1,1,1,1,1,1,1,0,", 0), 0u);
  EXPECT_NE(csv.find("\n511,1.1,1.1,1.1,1.1,1.1,1.1,1.1,1.1,0.02,"), std::string::npos);
  EXPECT_NE(csv.find(",0,\"an RMSE of "), std::string::npos);
  EXPECT_NE(r.out.find("worst corner   x "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("UNSTABLE: an RMSE of "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stable at 384 of 512 corners\n"), std::string::npos) << r.out;
  // and the default gains hold at every corner: exit 0
  const auto ok = run("tune robustness --params " + (src / "datasets" / "ardrone_model.yaml").string() +
                          " --plant linear --duration 12 --model-error 0.1,0.02", dir);
  EXPECT_EQ(ok.status, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("stable at 512 of 512 corners\n"), std::string::npos) << ok.out;
}

TEST(CliTune, RobustnessFliesTheRuntimeAsTheFlagsSay) {
  TempDir dir;
  const std::string params = (std::filesystem::path(COLIBRI_SOURCE_DIR) / "datasets" / "ardrone_model.yaml").string();
  const std::string base = "tune robustness --params " + params + " --plant linear --duration 12 --model-error 0.1,0.02";
  // GIVEN the same corners flown with the default delay compensation and with every delay predicted
  const auto vertical = run(base, dir), all = run(base + " --delay-compensation all", dir);
  ASSERT_EQ(vertical.status, 0) << vertical.err;
  ASSERT_EQ(all.status, 0) << all.err;
  // THEN the flights differ: the flag reaches them
  const auto nominal = [](const std::string& out) { return out.substr(out.find("nominal"), out.find('\n', out.find("nominal")) - out.find("nominal")); };
  EXPECT_NE(nominal(vertical.out), nominal(all.out)) << vertical.out << all.out;
  // and a value it does not know exits 2, naming it, before any flight
  const auto bad = run(base + " --delay-compensation sideways", dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--delay-compensation: unknown value \"sideways\" (expected none, vertical or all)"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.out.find("nominal"), std::string::npos) << bad.out;
}

TEST(CliTune, BadFilterTuningExitsTwoAndWritesNothing) {
  TempDir dir;
  const std::filesystem::path src(COLIBRI_SOURCE_DIR);
  const auto params = (src / "datasets" / "ardrone_model.yaml").string();
  const auto log = (src / "datasets" / "excite_ardrone_seed2_60s.csv").string();
  const auto out = dir / "tuned.yaml";
  for (const std::string& args : {"tune filter " + log + " --params " + params + " --algorithm LN_NOSUCH --out " + out.string(),
                                  "tune filter " + log + " --params " + params + " --algorithm LD_MMA --out " + out.string(),
                                  "tune filter " + log + " --params " + params + " --objective rmse --out " + out.string(),
                                  "tune filter " + log + " --params " + params + " --consistency-weight -1 --out " + out.string(),
                                  "tune filter " + log + " --params " + (dir / "none.yaml").string() + " --out " + out.string(),
                                  "tune gains --params " + params + " --seeds 4-1 --out " + out.string(),
                                  "tune gains --params " + params + " --missions circle,nowhere --out " + out.string(),
                                  "tune gains --params " + params + " --algorithm LD_MMA --out " + out.string(),
                                  "tune gains --params " + params + " --model-error 1.5,0.05 --out " + out.string(),
                                  "tune gains --params " + params + " --model-error 0.2 --out " + out.string(),
                                  "tune robustness --params " + params + " --model-error 0.2,-0.05",
                                  "tune robustness --params " + params + " --mission nowhere"}) {
    const auto r = run(args, dir);
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
  // A held-out flight without truth has nothing to score the filter against.
  write_text(dir / "notruth.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0,0,0,0,0,0,1,0,0,0\n0.005,0,0,0,0,0,0,1,0,0,0\n");
  const auto r = run("tune filter " + log + " --params " + params + " --validate " + (dir / "notruth.csv").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("notruth.csv: --validate needs ground truth (gt_* columns)"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliNavdata, DecodePrintsOneJsonLinePerPacketAndRefusesABadOne) {
  const auto fx = colibri::testing::fixtures_dir();
  if (fx.empty()) GTEST_SKIP() << "fixtures not found at " << COLIBRI_FIXTURES_DIR << "; navdata decode check skipped";
  TempDir dir;
  // two real packets back to back: two lines, each with its own values
  const std::string a = read_text(fx / "navdata/node-ar-drone_navdata_2012.bin"), b = read_text(fx / "navdata/node-ar-drone_navdata.bin");
  colibri::testing::write_text(dir / "two.bin", a + b);
  auto r = run("navdata decode " + (dir / "two.bin").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lines(r.out), 2);
  EXPECT_NE(r.out.find("\"checksum\":36358"), std::string::npos);
  EXPECT_NE(r.out.find("\"checksum\":46179"), std::string::npos);
  EXPECT_NE(r.out.find("\"battery_percent\":50"), std::string::npos);
  EXPECT_NE(r.out.find("\"major_state\":2"), std::string::npos);
  // a good packet then the bad-checksum one: one error naming the file, packet and byte; nothing printed
  colibri::testing::write_text(dir / "bad.bin", a + read_text(fx / "navdata/uav-pilot_demo_packet_badchecksum.bin"));
  r = run("navdata decode " + (dir / "bad.bin").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("bad.bin: packet 2 at file byte 1916"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("checksum 6944 does not match"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  r = run("navdata decode " + (dir / "missing.bin").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.bin: cannot open"), std::string::npos) << r.err;
}

TEST(CliImport, UnreadableCaptureExitsTwoAndWritesNothing) {
  TempDir dir;
  write_text(dir / "junk.pcap", "not a capture");
  const auto out = dir / "flight.csv";
  const auto r = run("import " + (dir / "junk.pcap").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("junk.pcap: cannot read the capture"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliImport, ATableUnderAMapSaysWhatItReadAndABadOneWritesNothing) {
  TempDir dir;
  write_text(dir / "m.yaml", "schema: colibri-map/1\ntime: {column: ms, scale: 0.001}\ncolumns:\n  vx: {column: a}\n"
                             "  vy: {constant: 0}\n  z: {column: h}\n  roll: {constant: 0}\n  pitch: {constant: 0}\n"
                             "  yaw: {constant: 0}\n");
  std::string table = "ms,a,h\n";
  for (int i = 0; i < 50; ++i) table += std::to_string(20 * i + (i >= 30 ? 40 : 0)) + ",0.1,1\n";
  write_text(dir / "t.csv", table);
  const auto out = dir / "flight.csv";
  auto r = run("import " + (dir / "t.csv").string() + " --map " + (dir / "m.yaml").string() + " --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("50 rows of "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0.000-1.020 s at 50.0 Hz (median step 20.0 ms), 1 gap over 1.5 steps (widest 60.0 ms); no commands"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(std::filesystem::exists(out));
  write_text(dir / "t.csv", "ms,a,h\n0,0.1,1\n20,0.1,\n");
  std::filesystem::remove(out);
  r = run("import " + (dir / "t.csv").string() + " --map " + (dir / "m.yaml").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("t.csv:3:3: column 'h': not a finite number"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliSimulate, ReplayFliesALogsCommandsAndRefusesALogWithout) {
  TempDir dir;
  const auto excite = dir / "excite.csv", out = dir / "replay.csv";
  ASSERT_EQ(run("simulate excite --duration 5 --seed 2 --out " + excite.string(), dir).status, 0);
  auto r = run("simulate replay " + excite.string() + " --seed 2 --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("replayed "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", from its truth); plant ardrone, seed 2: "), std::string::npos) << r.out;
  EXPECT_EQ(colibri::read_log(out).groups.gt, true);
  // A row without a command before rows with one; time that goes back.
  std::string text = read_text(excite);
  std::vector<std::string> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) rows.push_back(line);
  auto without_command = [](const std::string& line) {  // u_vx .. u_yaw (cells 2-5) emptied
    std::size_t first = line.find(','), fifth = first;
    for (int i = 0; i < 4; ++i) fifth = line.find(',', fifth + 1);
    return line.substr(0, first) + ",,,," + line.substr(fifth);
  };
  std::string holed = rows[0] + "\n";
  for (std::size_t i = 1; i < rows.size(); ++i) holed += (i == 7 ? without_command(rows[i]) : rows[i]) + "\n";
  write_text(dir / "holed.csv", holed);
  std::filesystem::remove(out);
  r = run("simulate replay " + (dir / "holed.csv").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("holed.csv:8: column 'u_vx': no command in this row"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  std::string back = rows[0] + "\n" + rows[1] + "\n" + rows[3] + "\n" + rows[2] + "\n";
  write_text(dir / "back.csv", back);
  r = run("simulate replay " + (dir / "back.csv").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("back.csv:4:1: column 't': time 0.005 does not increase"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliParams, ACameraInfoWithAnotherModelExitsTwoAndWritesNothing) {
  TempDir dir;
  write_text(dir / "cam.yaml",
             "image_width: 640\nimage_height: 360\ncamera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 180, 0, 0, 1]}\n"
             "distortion_model: equidistant\ndistortion_coefficients: {rows: 1, cols: 4, data: [0, 0, 0, 0]}\n");
  const auto out = dir / "p.yaml";
  const auto r = run("params camera --from " + (dir / "cam.yaml").string() + " --out " + out.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cam.yaml:4: distortion_model: \"equidistant\": only plumb_bob"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliSimulate, CalibrateRefusesNoFlightsAndAFlightThatIsNoHover) {
  TempDir dir;
  const auto md = dir / "table.md";
  auto r = run("simulate calibrate --markdown " + md.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("calibrate: no real flights to hold the simulator against"), std::string::npos) << r.err;
  // A flight with its truth, but shorter than the 10 s of hover the statistics need.
  const auto excite = dir / "excite.csv";
  ASSERT_EQ(run("simulate excite --duration 8 --seed 3 --out " + excite.string(), dir).status, 0);
  r = run("simulate calibrate --seeds 1 --hover " + excite.string() + " --markdown " + md.string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(excite.string() + ": under 10 s of steady hover"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(md));
}

TEST(CliLink, BadEmulatorAndFlightArgumentsExitTwoAndWriteNothing) {
  TempDir dir;
  const auto out = dir / "flight.csv";
  for (const std::string& args : {std::string("emulate --navdata-loss 2 --duration 1"), std::string("emulate --port-base 0 --duration 1"),
                                 std::string("emulate --burst-rate 0 --duration 1"), std::string("emulate --navdata-silent 5,2 --duration 1"),
                                 std::string("emulate --video-freeze 3,3 --duration 1"),
                                 std::string("emulate --freeze-every 2 --freeze-length 3 --duration 1"),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --gauges-every 10 --out " + out.string(),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --gauges " + out.string() +
                                     ".g --gauges-every 0 --out " + out.string(),
                                 std::string("emulate --lockstep --navdata-jitter 0.01 --duration 1"),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --lockstep --out " + out.string(),
                                 "fly hover --params " + (dir / "missing.yaml").string() + " --out " + out.string(),
                                 "fly nowhere --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --out " + out.string(),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --box 1,0,0,1,0,1 --out " + out.string(),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --drone drone.local --out " + out.string(),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --drone 127.0.0.1:5554 --out " + out.string(),
                                 "fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --drone '' --out " + out.string(),
                                 std::string("import x.pcap --port-base 70000 --out ") + out.string(),
                                 std::string("import x.pcap --port-base 5554 --at-port 5556 --out ") + out.string()}) {
    const auto r = run(args, dir);
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

TEST(CliLink, AddingTruthNeedsATruthRowForEveryRowAndWritesNothingElse) {
  TempDir dir;
  const std::string header = "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw";
  write_text(dir / "flight.csv", header + "\n0.005,0,0,0,0,0,0,1,0,0,0\n0.010,0,0,0,0,0,0,1,0,0,0\n");
  write_text(dir / "navdata_only.csv", header + "\n0.005,0,0,0,0,0,0,1,0,0,0\n");
  const std::string gt = ",gt_x,gt_y,gt_z,gt_yaw,gt_vx,gt_vy,gt_vz,gt_yawrate";
  write_text(dir / "truth.csv", header + gt + "\n0.005,0,0,0,0,0,0,1,0,0,0,1,2,1,0,0,0,0,0\n0.0102,0,0,0,0,0,0,1,0,0,0,1,2,1,0,0,0,0,0\n");
  write_text(dir / "short.csv", header + gt + "\n0.005,0,0,0,0,0,0,1,0,0,0,1,2,1,0,0,0,0,0\n");
  const auto out = dir / "joined.csv";
  for (const std::string truth : {"navdata_only.csv", "short.csv"}) {
    const auto r = run("log add-truth " + (dir / "flight.csv").string() + " --truth " + (dir / truth).string() + " --out " + out.string(), dir);
    EXPECT_EQ(r.status, 2) << truth << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(truth), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << truth;
  }
  const auto r = run("log add-truth " + (dir / "flight.csv").string() + " --truth " + (dir / "truth.csv").string() + " --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto joined = run("log check " + out.string(), dir);
  EXPECT_NE(joined.out.find("2 rows, 0.005 s"), std::string::npos) << joined.out;
  EXPECT_NE(joined.out.find("groups: gt"), std::string::npos) << joined.out;
}

// Truth on another clock (motion capture's), lined up by altitude.
TEST(CliLink, AddingTruthOnAnotherClockFindsItsOffset) {
  TempDir dir;
  const auto flight = dir / "excite.csv";
  ASSERT_EQ(run("simulate excite --duration 20 --seed 3 --out " + flight.string(), dir).status, 0);
  colibri::FlightLog log = colibri::read_log(flight), truth = log;
  for (colibri::LogRow& r : truth.rows) r.t += 0.3, r.nav.t += 0.3;  // its clock 0.3 s ahead
  for (colibri::LogRow& r : log.rows) r.has_gt = false;
  log.groups.gt = false;
  truth.events.clear();
  colibri::write_log(dir / "flight.csv", log);
  colibri::write_log(dir / "truth.csv", truth);
  const auto out = dir / "joined.csv";
  const auto r = run("log add-truth " + (dir / "flight.csv").string() + " --truth " + (dir / "truth.csv").string() + " --align 2 --out " +
                         out.string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("truth time = log time \\+ ([0-9.]+) s \\(altitude correlation ([0-9.]+)\\)")))
      << r.out;
  // The sonar's noise and slow offset against the truth: 8 ms off over 8 s of flight, 3 ms over 20 s.
  EXPECT_NEAR(std::stod(m[1].str()), 0.3, 0.005);
  EXPECT_GT(std::stod(m[2].str()), 0.99);
  const colibri::FlightLog joined = colibri::read_log(out);
  const colibri::LogRow& mid = joined.rows[joined.rows.size() / 2];
  EXPECT_NEAR(mid.gt(colibri::kZ), colibri::read_log(flight).rows[joined.rows.size() / 2].gt(colibri::kZ), 1e-3);
}

TEST(CliLink, FlyingToADroneThatDoesNotAnswerFailsWithOneLineAndWritesNothing) {
  TempDir dir;
  const auto out = dir / "flight.csv";
  // Nothing listens on this loopback port: the wake-up gets no navdata within the 5 s timeout.
  const auto r = run("fly hover --params " + std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml --drone 127.0.0.1 --port-base 25954 --out " +
                         out.string(),
                     dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("AR.Drone at 127.0.0.1:25954: no navdata within 5 s of the wake-up packet"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// The subcommand names a help text lists under "Subcommands:".
std::set<std::string> subcommands_in(const std::string& help) {
  std::set<std::string> out;
  const auto at = help.find("Subcommands:");
  if (at == std::string::npos) return out;
  std::istringstream in(help.substr(at));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream w(line);
    std::string name;
    if (w >> name) out.insert(name);
  }
  return out;
}

TEST(CliExit, EachWayAFlightEndsHasAStatusOfItsOwnInTheReadme) {
  using colibri::flight::EndCause;
  namespace apps = colibri::apps;
  const std::string readme = read_text(std::filesystem::path(COLIBRI_SOURCE_DIR) / "README.md");
  std::set<int> seen;
  for (const EndCause c : {EndCause::kStopped, EndCause::kBox, EndCause::kEstimateLost, EndCause::kLinkLost, EndCause::kBattery,
                           EndCause::kEmergency, EndCause::kTakeOff, EndCause::kLinkEnded, EndCause::kStalled}) {
    const int s = apps::exit_status(c);
    EXPECT_GE(s, 10);
    EXPECT_TRUE(seen.insert(s).second) << s << " twice";
    EXPECT_NE(readme.find("\n| " + std::to_string(s) + " | `fly"), std::string::npos) << s << " is not in the README's table";
  }
  EXPECT_EQ(apps::exit_status(EndCause::kCompleted), 0);
  EXPECT_NE(readme.find("\n| " + std::to_string(apps::kExitRefused) + " | `ident`"), std::string::npos);
  EXPECT_NE(readme.find("\n| " + std::to_string(apps::kExitNotLanded) + " | `fly`"), std::string::npos);
}

TEST(CliDocs, EveryCommandShownInTheDocsExistsWithItsFlags) {
  // Every "colibri ..." in the README and docs/ (code blocks and inline code): its subcommands
  // exist, and every --flag shown is in that subcommand's --help.
  TempDir dir;
  std::vector<std::filesystem::path> pages{std::filesystem::path(COLIBRI_SOURCE_DIR) / "README.md"};
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(COLIBRI_SOURCE_DIR) / "docs"))
    if (e.path().extension() == ".md") pages.push_back(e.path());
  std::map<std::string, std::string> help;  // chain -> its --help text
  auto help_of = [&](const std::string& chain) -> const std::string& {
    auto it = help.find(chain);
    if (it == help.end()) {
      const auto r = run(chain + (chain.empty() ? "" : " ") + "--help", dir);
      it = help.emplace(chain, r.status == 0 ? r.out : std::string()).first;
    }
    return it->second;
  };
  const std::regex cmd("(^|[`\\s(])colibri ([^`\n|]*)");
  int checked = 0;
  for (const auto& page : pages) {
    const std::string text = read_text(page);
    for (std::sregex_iterator m(text.begin(), text.end(), cmd), end; m != end; ++m) {
      std::istringstream words((*m)[2].str());
      std::string chain, w;
      std::vector<std::string> rest;
      bool in_chain = true;
      while (words >> w) {
        if (in_chain && subcommands_in(help_of(chain)).count(w)) {
          chain += (chain.empty() ? "" : " ") + w;
          continue;
        }
        in_chain = false;
        rest.push_back(w);
      }
      if (chain.empty()) continue;  // prose ("colibri is ..."), not a command
      ++checked;
      const std::string& h = help_of(chain);
      ASSERT_FALSE(h.empty()) << page.filename() << ": colibri " << chain;
      for (std::string f : rest) {
        if (f.rfind("--", 0) != 0 || f == "--") continue;
        f = f.substr(0, f.find_first_of("=,]\"'"));
        EXPECT_NE(h.find(f), std::string::npos) << page.filename() << ": colibri " << chain << " has no " << f;
      }
    }
  }
  EXPECT_GT(checked, 30);
}

TEST(CliDocs, EveryParameterFileKeyIsDocumented) {
  // Every key `colibri params defaults` writes is named in docs/formats.md or, for the simulator's
  // section, docs/simulator.md.
  TempDir dir;
  const auto r = run("params defaults", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string docs = read_text(std::filesystem::path(COLIBRI_SOURCE_DIR) / "docs/formats.md") +
                           read_text(std::filesystem::path(COLIBRI_SOURCE_DIR) / "docs/simulator.md");
  const std::regex key("^\\s*(?:- )?([A-Za-z_][A-Za-z0-9_]*):");
  std::istringstream in(r.out);
  int keys = 0;
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, key)) continue;
    ++keys;
    const std::regex word("(^|[^A-Za-z0-9_])" + m[1].str() + "([^A-Za-z0-9_]|$)");
    EXPECT_TRUE(std::regex_search(docs, word)) << "parameter key '" << m[1].str() << "' is in no doc";
  }
  EXPECT_GT(keys, 80);
}

}  // namespace
