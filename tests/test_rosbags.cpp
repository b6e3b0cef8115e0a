// ROS 1 bags of ardrone_autonomy into flight logs. The bags are written by
// tests/write_ardrone_bag.py with Debian's python3-rosbag and ardrone_autonomy's own message
// definitions; the tests skip, saying so, where /usr/bin/python3 cannot import rosbag.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/rosbags/bag.hpp"
#include "test_helpers.hpp"

namespace colibri::rosbags {
namespace {

using colibri::testing::TempDir;

bool have_python_rosbag() { return std::system("/usr/bin/python3 -c 'import rosbag, genpy' 2>/dev/null") == 0; }

std::filesystem::path write_bag(const TempDir& dir, const std::string& name, double seconds, const std::string& kind = "good") {
  const auto path = dir / name;
  const std::string cmd = "/usr/bin/python3 " + std::string(COLIBRI_SOURCE_DIR) + "/tests/write_ardrone_bag.py " + path.string() + " " +
                          std::to_string(seconds) + " 200 " + kind;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return path;
}

std::string error_of(const std::filesystem::path& bag, const BagOptions& o = {}) {
  try {
    import_bag(bag, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RosBags, ArdroneAutonomysNavdataAndCommandsInColibrisUnitsAndSigns) {
  if (!have_python_rosbag()) GTEST_SKIP() << "/usr/bin/python3 has no rosbag (python3-rosbag): no bag to read";
  TempDir dir;
  // GIVEN 60 s of navdata at 200 Hz on the drone's clock and commands at 30 Hz on the host's
  const BagImport b = import_bag(write_bag(dir, "flight.bag", 60.0), BagOptions{});
  const FlightLog& log = b.log;
  // THEN a row per navdata message, on the drone's clock: 5 ms apart exactly (to float32's tm)
  ASSERT_EQ(log.rows.size(), 12000u);
  EXPECT_TRUE(log.groups.link);
  EXPECT_NEAR(log.rows.back().t, 59.995, 1e-5);
  EXPECT_NE(b.notes[1].find("drone's clock"), std::string::npos) << b.notes[1];
  // and at t = 10 s the writer's values, in colibri's units and signs
  const LogRow& r = log.rows[2000];
  EXPECT_NEAR(r.t, 10.0, 1e-5);
  EXPECT_NEAR(r.nav.vx_b, 0.4 * std::sin(10.0), 1e-6);
  EXPECT_NEAR(r.nav.vy_b, -0.2, 1e-6);
  EXPECT_NEAR(r.nav.z, 2.0, 1e-9);
  constexpr double deg = std::numbers::pi / 180.0;
  EXPECT_NEAR(r.nav.roll, 2 * deg, 1e-6);
  EXPECT_NEAR(r.nav.pitch, -3 * deg, 1e-6);
  EXPECT_NEAR(r.nav.yaw, wrap_angle(220 * deg), 1e-5);
  EXPECT_EQ(r.seq, 2000u);
  EXPECT_EQ(r.state, "flying");
  // and the command in force: the one sent at 10 s, moved onto the drone's clock
  ASSERT_TRUE(r.has_u);
  EXPECT_NEAR(r.u(0), 0.5 * std::sin(10.0), 0.02);
  EXPECT_EQ(r.u(1), -0.25);
  EXPECT_EQ(r.u(2), 0.1);
  EXPECT_EQ(r.u(3), 0.3);
  EXPECT_TRUE(std::all_of(log.rows.begin(), log.rows.end(), [](const LogRow& x) { return x.has_u; }));
}

TEST(RosBags, WithoutTheDronesClockTheStampsAreTakenAndSaidToBe) {
  if (!have_python_rosbag()) GTEST_SKIP() << "/usr/bin/python3 has no rosbag (python3-rosbag): no bag to read";
  TempDir dir;
  const BagImport b = import_bag(write_bag(dir, "notm.bag", 5.0, "no-tm"), BagOptions{});
  ASSERT_EQ(b.log.rows.size(), 1000u);
  EXPECT_NE(b.notes[1].find("the host's clock, with the link's jitter"), std::string::npos) << b.notes[1];
}

TEST(RosBags, AnotherTypeOnTheTopicATruncatedBagAndAMissingTopicNameThePlace) {
  if (!have_python_rosbag()) GTEST_SKIP() << "/usr/bin/python3 has no rosbag (python3-rosbag): no bag to read";
  TempDir dir;
  const auto wrong = write_bag(dir, "wrong.bag", 2.0, "wrong-type");
  EXPECT_EQ(error_of(wrong), wrong.string() + ": topic /ardrone/navdata holds geometry_msgs/Twist, not ardrone_autonomy/Navdata (--navdata-topic)");
  const auto good = write_bag(dir, "good.bag", 5.0);
  // A bag cut short (a recorder killed): the record it ends in, where, and what repairs it.
  const std::string bytes = colibri::testing::read_text(good);
  colibri::testing::write_text(dir / "cut.bag", bytes.substr(0, bytes.size() / 2));
  const std::string cut = error_of(dir / "cut.bag");
  EXPECT_EQ(cut.rfind((dir / "cut.bag").string() + ": record 2 at byte 4117: its data claim ", 0), 0u) << cut;
  EXPECT_NE(cut.find("past the file's end (cut short? rosbag reindex repairs a bag whose recording stopped)"), std::string::npos) << cut;
  BagOptions o;
  o.navdata_topic = "/drone/navdata";
  EXPECT_EQ(error_of(good, o), good.string() + ": no message on /drone/navdata (--navdata-topic)");
  colibri::testing::write_text(dir / "text.bag", "not a bag\n");
  EXPECT_EQ(error_of(dir / "text.bag"), (dir / "text.bag").string() + ": not a ROS bag of version 2.0 (it does not begin with #ROSBAG V2.0)");
}

TEST(RosBags, ImportingABagSaysWhatItReadOrWritesNothing) {
  if (!have_python_rosbag()) GTEST_SKIP() << "/usr/bin/python3 has no rosbag (python3-rosbag): no bag to read";
  TempDir dir;
  const auto good = write_bag(dir, "good.bag", 5.0);
  const auto out = dir / "log.csv";
  auto r = colibri::testing::run_colibri("import " + good.string() + " --out " + out.string(), dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("1000 rows of " + good.string() + ", 0.000-4.995 s at 200.0 Hz (median step 5.0 ms), 0 gaps", 0), 0u) << r.out;
  EXPECT_EQ(read_log(out).rows.size(), 1000u);
  std::filesystem::remove(out);
  // The commands looked for on the navdata's topic of another recording: another type there.
  r = colibri::testing::run_colibri("import " + good.string() + " --navdata-topic /cmd_vel --cmd-topic /ardrone/navdata --out " + out.string(),
                                    dir.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("topic /cmd_vel holds geometry_msgs/Twist, not ardrone_autonomy/Navdata (--navdata-topic)"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace colibri::rosbags
