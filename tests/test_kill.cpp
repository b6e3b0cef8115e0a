// A `colibri fly` killed outright (SIGKILL: no handler runs, nothing lands or closes) against the
// emulator in real time: what it leaves behind must be a log that reads, up to its last 0.2 s.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "colibri/core/flight_log.hpp"
#include "emulator_helpers.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

TEST(Kill, AFlyKilledMidFlightLeavesAReadablePartialLogUpToItsLastTenthOfASecond) {
  colibri::testing::TempDir dir;
  const int base = colibri::testing::port_base(0);
  const std::string bin = COLIBRI_BINARY, params_file = std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml";
  const std::string d = dir.path().string();
  // The kill's wall time and the partial log's last write, both in ns since the epoch.
  const std::string script = bin + " emulate --params " + params_file + " --no-video --duration 30 --port-base " + std::to_string(base) +
                             " >" + d + "/emu.txt 2>&1 & e=$!; sleep 0.5; " + bin + " fly hover --params " + params_file +
                             " --drone 127.0.0.1 --port-base " + std::to_string(base) + " --out " + d + "/f.csv >" + d +
                             "/fly.txt 2>&1 & f=$!; sleep 7; kill -KILL $f; date +%s%N >" + d + "/killed.txt; wait $f; stat -c %.9Y " + d +
                             "/f.csv.partial >" + d + "/written.txt; kill -INT $e; wait $e; true";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);
  // THEN the log is where a killed writer leaves it, whole rows up to its last flush
  ASSERT_TRUE(std::filesystem::exists(dir / "f.csv.partial")) << colibri::testing::read_text(dir / "fly.txt");
  EXPECT_FALSE(std::filesystem::exists(dir / "f.csv"));
  const FlightLog log = read_log(dir / "f.csv.partial");
  EXPECT_GT(log.rows.size(), 400u);  // take-off and at least 2 s of flight at 200 Hz
  const auto check = colibri::testing::run_colibri("log check " + (dir / "f.csv.partial").string(), dir.path());
  EXPECT_EQ(check.status, 0) << check.err;
  // AND its last write came at most 0.2 s before the kill (a flush every 0.1 s of rows)
  const double killed_s = std::stod(colibri::testing::read_text(dir / "killed.txt")) * 1e-9;
  const double written_s = std::stod(colibri::testing::read_text(dir / "written.txt"));
  EXPECT_LT(killed_s - written_s, 0.2);
  EXPECT_GT(killed_s - written_s, -0.05);  // written before the kill
}

}  // namespace
}  // namespace colibri
