// Missions: the paper's experiments, analytic feed-forward, and mission files with line-numbered errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "colibri/core/error.hpp"
#include "colibri/missions/mission.hpp"
#include "test_helpers.hpp"

namespace colibri::missions {
namespace {

using colibri::testing::TempDir;
using colibri::testing::write_text;

TEST(Missions, EightIsThePapersExperimentFour) {
  const auto m = builtin("eight");
  ASSERT_TRUE(m);
  const double t = 2.7;
  const auto r = m->at(t);
  EXPECT_NEAR(r.x(0), 0.5 * std::sin(0.8 * t), 1e-12);
  EXPECT_NEAR(r.x(1), std::sin(0.4 * t), 1e-12);
  EXPECT_NEAR(r.x(2), 1.2 + 0.5 * std::sin(0.4 * t), 1e-12);
  EXPECT_NEAR(r.x(3), -std::numbers::pi / 6 * std::sin(0.4 * t), 1e-12);
  const auto c = builtin("circle")->at(t);
  EXPECT_NEAR(c.x(0), std::sin(0.8 * t), 1e-12);
  EXPECT_NEAR(c.x(1), std::cos(0.8 * t), 1e-12);
}

TEST(Missions, FeedForwardIsTheTrajectorysDerivative) {
  for (const char* name : {"circle", "eight"}) {
    const auto m = builtin(name);
    for (double t : {0.0, 1.3, 7.9}) {
      const double h = 1e-5;
      const auto a = m->at(t - h), b = m->at(t + h), r = m->at(t);
      for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(r.xd(i), (b.x(i) - a.x(i)) / (2 * h), 1e-6) << name << " axis " << i;
        EXPECT_NEAR(r.xdd(i), (b.xd(i) - a.xd(i)) / (2 * h), 1e-6) << name << " axis " << i;
      }
    }
  }
}

TEST(Missions, HouseCornersChangeEveryFiveSeconds) {
  const auto m = builtin("waypoints");
  const auto corners = m->corners();
  ASSERT_EQ(corners.size(), 6u);
  EXPECT_DOUBLE_EQ(m->duration(), 30.0);
  EXPECT_EQ(m->at(4.99).x, corners[0].x);
  EXPECT_EQ(m->at(5.0).x, corners[1].x);
  EXPECT_EQ(m->at(99.0).x, corners[5].x);
  EXPECT_EQ(m->at(12.0).xd, Vec4::Zero());
  // every corner differs from the one before, in 3D
  for (std::size_t i = 1; i < 5; ++i) EXPECT_GT((corners[i].x - corners[i - 1].x).norm(), 0.4);
  EXPECT_EQ(builtin("hover")->pushes().size(), 3u);
}

TEST(Missions, FilesOfEachKind) {
  TempDir dir;
  write_text(dir / "w.yaml", "name: two\nwaypoints:\n  - {x: 0, y: 0, z: 1, dwell: 2}\n  - {x: 1, y: 0, z: 1.5, yaw: 0.5, dwell: 3}\n");
  auto m = load((dir / "w.yaml").string());
  EXPECT_EQ(m->name(), "two");
  EXPECT_DOUBLE_EQ(m->duration(), 5.0);
  EXPECT_EQ(m->at(2.5).x, Vec4(1, 0, 1.5, 0.5));
  write_text(dir / "s.yaml",
             "duration: 20\nsinusoids:\n  x: {terms: [{amplitude: 0.5, omega: 1.0}]}\n  z: {offset: 1.1}\n");
  m = load((dir / "s.yaml").string());
  EXPECT_NEAR(m->at(1.0).x(0), 0.5 * std::sin(1.0), 1e-12);
  EXPECT_NEAR(m->at(1.0).xd(0), 0.5 * std::cos(1.0), 1e-12);
  EXPECT_DOUBLE_EQ(m->at(1.0).x(2), 1.1);
  write_text(dir / "p.csv", "t,x,y,z,yaw\n0,0,0,1,3.0\n2,1,0,1,-3.0\n");
  write_text(dir / "p.yaml", "setpoints: p.csv\n");
  m = load((dir / "p.yaml").string());
  EXPECT_NEAR(m->at(1.0).x(0), 0.5, 1e-12);
  EXPECT_NEAR(m->at(1.0).xd(0), 0.5, 1e-12);
  // yaw goes the short way across pi
  EXPECT_NEAR(std::abs(m->at(1.0).x(3)), std::numbers::pi, 1e-9);
}

TEST(Missions, ASequenceFliesEachPartFromItsOwnStartAndRepeats) {
  // GIVEN circle (60 s), eight cut to 30 s and a file's two waypoints (5 s), twice over
  TempDir dir;
  write_text(dir / "w.yaml", "waypoints:\n  - {x: 0, y: 0, z: 1, dwell: 2}\n  - {x: 1, y: 0, z: 1.5, dwell: 3}\n");
  write_text(dir / "seq.yaml", "sequence: [circle, {mission: eight, duration: 30}, w.yaml, hover]\nrepeat: 2\n");
  const auto m = load((dir / "seq.yaml").string());
  const auto circle = builtin("circle"), eight = builtin("eight"), hover = builtin("hover");
  EXPECT_EQ(m->name(), "seq");
  EXPECT_DOUBLE_EQ(m->duration(), 2 * (60.0 + 30.0 + 5.0 + 40.0));
  // THEN each part runs on its own clock, feed-forward and all
  EXPECT_EQ(m->at(10.0).x, circle->at(10.0).x);
  EXPECT_EQ(m->at(70.0).xd, eight->at(10.0).xd);
  EXPECT_TRUE(m->at(89.9).x.isApprox(eight->at(29.9).x, 1e-12));
  EXPECT_EQ(m->at(92.5).x, Vec4(1, 0, 1.5, 0));   // the file's second waypoint
  EXPECT_EQ(m->at(135.0 + 10.0).x, circle->at(10.0).x);  // the second pass
  // AND the hover's three pushes come at their times in both passes
  const std::vector<Push> pushes = m->pushes();
  ASSERT_EQ(pushes.size(), 6u);
  EXPECT_DOUBLE_EQ(pushes[0].t, 95.0 + 10.0);
  EXPECT_DOUBLE_EQ(pushes[5].t, 135.0 + 95.0 + 30.0);
  EXPECT_EQ(pushes[1].dv_w, hover->pushes()[1].dv_w);
  // AND the waypoints' corners too
  const auto corners = m->corners();
  ASSERT_EQ(corners.size(), 2u * 3u);  // the file's two and the hover's one, per pass
  EXPECT_DOUBLE_EQ(corners[1].t_start, 92.0);
  EXPECT_DOUBLE_EQ(corners[1].t_end, 95.0);
  // AND after the end, the last part on its own clock
  EXPECT_EQ(m->at(m->duration() + 1.0).x, hover->at(41.0).x);
}

void expect_error(const TempDir& dir, const std::string& text, const std::string& needle) {
  write_text(dir / "bad.yaml", text);
  try {
    load((dir / "bad.yaml").string());
    ADD_FAILURE() << "no error for: " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Missions, ErrorsNameTheLine) {
  TempDir dir;
  expect_error(dir, "waypoints:\n  - {x: 0, y: 0, z: 1, dwell: 2}\n  - {x: 0, y: 0, z: 1, dwel: 2}\n", "bad.yaml:3: waypoints[1].dwel: unknown key");
  expect_error(dir, "waypoints:\n  - {x: 0, y: abc, z: 1, dwell: 2}\n", "bad.yaml:2: waypoints[0].y: expected a number, got \"abc\"");
  expect_error(dir, "waypoints:\n  - {x: 0, y: 0, z: 1, dwell: 0}\n", "waypoints[0].dwell: must be > 0");
  expect_error(dir, "sinusoids:\n  z: {offset: 1}\n", "need a duration");
  expect_error(dir, "name: x\n", "exactly one of");
  expect_error(dir, "duration: 5\nwaypoints:\n  - {x: 0, y: 0, z: 1, dwell: 2}\n", "bad.yaml:1: duration: unknown key");
  write_text(dir / "q.csv", "t,x,y,z,yaw\n0,0,0,1,0\n1,0,0,1,0\n1,0,0,1,0\n");
  expect_error(dir, "setpoints: q.csv\n", "q.csv:4: t must increase");
  EXPECT_THROW(load("no-such-mission"), InputError);
  expect_error(dir, "sequence: [circle, cirle]\n", "bad.yaml:1: sequence[1]: mission '");
  expect_error(dir, "sequence: [circle]\nrepeat: 1.5\n", "bad.yaml:2: repeat: must be a whole number >= 1");
  expect_error(dir, "sequence:\n  - {mission: circle, duration: -1}\n", "bad.yaml:2: sequence[0].duration: must be > 0 s");
  expect_error(dir, "sequence:\n  - {mision: circle}\n", "sequence[0].mision: unknown key");
  expect_error(dir, "sequence: [bad.yaml]\n", "nested more than 8 deep");
  expect_error(dir, "sequence: [/dev/zero]\n", "bad.yaml:1: sequence[0]: /dev/zero: not a regular file");
}

}  // namespace
}  // namespace colibri::missions
