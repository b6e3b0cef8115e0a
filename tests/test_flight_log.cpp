// Flight log version 1: round trip, column order, streaming flushes and malformed inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/log_trim.hpp"
#include "test_helpers.hpp"

namespace colibri {
namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;
using colibri::testing::write_text;

LogRow make_row(int i) {
  LogRow r;
  r.t = 0.005 * i;
  r.u = Vec4(0.1 * std::sin(i), -0.5, 0.25, std::cos(i) * 0.9);
  r.nav.t = r.t;
  r.nav.vx_b = 0.123456789 * i;
  r.nav.vy_b = -0.01 * i;
  r.nav.z = 1.2 + 1e-4 * i;
  r.nav.roll = 0.01;
  r.nav.pitch = -0.02;
  r.nav.yaw = 3.0;
  r.has_vis = (i % 7 == 0);
  r.vis = VisualFix{r.t - 0.1, 0.5 + i * 1e-3, -0.25};
  if (r.has_vis && i % 2 == 0) r.vis_yaw = 0.1 - i * 1e-3;  // not every fix has a heading
  r.has_gt = true;
  r.gt << 1, 2, 3, 0.5, 0.1, 0.2, 0.3, 0.4;
  r.has_ref = (i % 2 == 0);
  r.ref << 0, 0, 1.2, 0;
  r.event = i == 3 ? "push, \"hard\"" : "";
  return r;
}

TEST(FlightLog, RoundTripKeepsEveryValue) {
  TempDir dir;
  LogGroups g;
  g.vis = g.gt = g.ref = g.event = g.mark = true;
  {
    LogWriter w(dir / "a.csv", g);
    for (int i = 0; i < 50; ++i) w.write(make_row(i));
    w.close();
  }
  const FlightLog log = read_log(dir / "a.csv");
  ASSERT_EQ(log.rows.size(), 50u);
  EXPECT_EQ(log.groups, g);
  for (int i = 0; i < 50; ++i) {
    const LogRow a = make_row(i);
    const LogRow& b = log.rows[static_cast<std::size_t>(i)];
    EXPECT_EQ(b.t, a.t);  // time is written exactly
    EXPECT_NEAR(b.u(0), a.u(0), 1e-9);
    EXPECT_NEAR(b.nav.vx_b, a.nav.vx_b, 1e-8 * std::abs(a.nav.vx_b) + 1e-15);
    EXPECT_EQ(b.has_vis, a.has_vis);
    if (a.has_vis) {
      EXPECT_EQ(b.vis.t_capture, a.vis.t_capture);
    }
    ASSERT_EQ(b.vis_yaw.has_value(), a.vis_yaw.has_value()) << i;
    if (a.vis_yaw) {
      EXPECT_NEAR(*b.vis_yaw, *a.vis_yaw, 1e-12);
    }
    EXPECT_EQ(b.has_ref, a.has_ref);
    EXPECT_NEAR(b.gt(7), 0.4, 1e-12);
    EXPECT_EQ(b.event, a.event);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "a.csv.partial"));
}

TEST(FlightLog, ColumnsInAnyOrderAndUnknownColumnsIgnored) {
  TempDir dir;
  write_text(dir / "b.csv",
             "yaw,note,z,vy,vx,pitch,roll,u_yaw,u_z,u_vy,u_vx,t\n"
             "0.1,hello,1.5,0.2,0.3,0.01,0.02,0.4,0.5,0.6,0.7,1.0\n"
             "0.2,world,1.6,0.2,0.3,0.01,0.02,-0.4,-0.5,-0.6,-0.7,1.5\r\n");
  const FlightLog log = read_log(dir / "b.csv");
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[0].t, 1.0);
  EXPECT_EQ(log.rows[0].u(0), 0.7);
  EXPECT_EQ(log.rows[0].u(3), 0.4);
  EXPECT_EQ(log.rows[1].nav.z, 1.6);
  EXPECT_EQ(log.rows[1].nav.yaw, 0.2);
  EXPECT_FALSE(log.groups.vis || log.groups.gt || log.groups.event);
}

TEST(FlightLog, WriterFlushesSoAKilledProcessLeavesAReadableLog) {
  // GIVEN a writer that has been handed 1 s of rows and never closed
  TempDir dir;
  LogWriter w(dir / "c.csv", LogGroups{});
  for (int i = 0; i <= 200; ++i) w.write(make_row(i));
  // THEN the partial file on disk already holds rows up to at least 0.9 s, and the target is untouched
  write_text(dir / "copy.csv", read_text(w.partial_path()));
  const FlightLog log = read_log(dir / "copy.csv");
  ASSERT_FALSE(log.rows.empty());
  EXPECT_GE(log.rows.back().t, 0.9);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.csv"));
}

TEST(FlightLog, AnExistingLogIsReplacedOnlyByACompleteOne) {
  TempDir dir;
  write_text(dir / "d.csv", "old contents");
  {
    LogWriter w(dir / "d.csv", LogGroups{});
    w.write(make_row(1));
    // destroyed without close(): as if the run failed
  }
  EXPECT_EQ(read_text(dir / "d.csv"), "old contents");
  EXPECT_TRUE(std::filesystem::exists(dir / "d.csv.partial"));
}

struct BadLog {
  const char* name;
  const char* text;
  const char* expect;  // must appear in the message
};

constexpr const char* kHeader = "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw";
constexpr const char* kRow1 = "0,0,0,0,0,0,0,1,0,0,0";

std::string doc(const std::string& extra_header, const std::string& row2) {
  return std::string(kHeader) + extra_header + "\n" + row2;
}

class MalformedLog : public ::testing::TestWithParam<BadLog> {};

TEST_P(MalformedLog, GivesOneClearErrorNamingThePlace) {
  TempDir dir;
  const auto path = dir / "bad.csv";
  write_text(path, GetParam().text);
  try {
    read_log(path);
    FAIL() << "no error for " << GetParam().name;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find(GetParam().expect), std::string::npos) << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    // The command line gives the same message as one line on stderr, and exit status 2.
    const auto r = colibri::testing::run_colibri("log check " + path.string(), dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err, "colibri: " + msg + "\n");
  }
}

const std::string kOk = std::string(kRow1) + "\n";
// Strings that must outlive the parameter table.
const std::string kCases[] = {
    "",                                                                              // 0 empty
    std::string(kHeader) + "\n",                                                     // 1 header only
    "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch\n0,0,0,0,0,0,0,1,0,0\n",               // 2 missing yaw
    doc("", kOk + "0.1,0,0,0,0,abc,0,1,0,0,0\n"),                                     // 3 non-numeric
    doc("", kOk + "0.1,0,0,0,0,0,0,nan,0,0,0\n"),                                     // 4 NaN
    doc("", kOk + "0.1,0,0,0,0,0,0,1,inf,0,0\n"),                                     // 5 infinity
    doc("", kOk + "0,0,0,0,0,0,0,1,0,0,0\n"),                                         // 6 time repeats
    doc("", kOk + "-0.1,0,0,0,0,0,0,1,0,0,0\n"),                                      // 7 time goes back
    doc("", kOk + "0.1,0,0,0,0,0,0,1,0,0\n"),                                         // 8 too few fields
    doc("", kOk + "0.1,0,0,0,0,0,0,1,0,0,0,7\n"),                                     // 9 too many fields
    doc("", kOk + "0.1,0,0,0,0,,0,1,0,0,0\n"),                                        // 10 empty required cell
    doc("", kOk + "0.1,1.5,0,0,0,0,0,1,0,0,0\n"),                                     // 11 command out of range
    doc(",vis_t,vis_x", "0,0,0,0,0,0,0,1,0,0,0,,\n"),                                 // 12 partial group
    doc(",vis_t,vis_x,vis_y", "0.2,0,0,0,0,0,0,1,0,0,0,0.1,0.5,\n"),                  // 13 partial cells
    doc(",vis_t,vis_x,vis_y", "0.2,0,0,0,0,0,0,1,0,0,0,0.3,0.5,0.1\n"),               // 14 fix from the future
    std::string("t,t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0,0,0,0,0,0,0,1,0,0,0\n"),  // 15 duplicate
    std::string(kHeader) + ",\n" + kRow1 + ",\n",                                     // 16 empty column name
    doc("", kOk + "\n0.2,0,0,0,0,0,0,1,0,0,0\n"),                                     // 17 blank line inside
    doc(",event", "0,0,0,0,0,0,0,1,0,0,0,\"unterminated\n"),                          // 18 bad quoting
    doc("", kOk + "0.1,0,0,0,0,0,0,1e999,0,0,0\n"),                                   // 19 overflow
    doc("", kOk + "0.1,0,0,0,0,0,0,1.2.3,0,0,0\n"),                                   // 20 trailing garbage
    doc(",gt_x,gt_y,gt_z,gt_yaw,gt_vx,gt_vy,gt_vz", kOk),                             // 21 gt group short
    "\n\n",                                                                            // 22 blank header
    doc(",est_x,est_y,est_z,est_yaw,est_vx,est_vy,est_vz,est_yawrate",
        "0,0,0,0,0,0,0,1,0,0,0,1,2,3,x,5,6,7,8\n"),                                   // 23 bad est cell
    doc(",vis_yaw", "0,0,0,0,0,0,0,1,0,0,0,0.2\n"),                                   // 24 heading, no fix columns
    doc(",vis_t,vis_x,vis_y,vis_yaw", "0.2,0,0,0,0,0,0,1,0,0,0,,,,0.2\n"),            // 25 heading without its fix
};

INSTANTIATE_TEST_SUITE_P(
    Cases, MalformedLog,
    ::testing::Values(BadLog{"empty", kCases[0].c_str(), "empty file"},
                      BadLog{"header only", kCases[1].c_str(), ":1: header but no data rows"},
                      BadLog{"missing column", kCases[2].c_str(), ":1: missing required column 'yaw'"},
                      BadLog{"non-numeric", kCases[3].c_str(), ":3:6: column 'vx': not a number: \"abc\""},
                      BadLog{"nan", kCases[4].c_str(), ":3:8: column 'z': value is not finite"},
                      BadLog{"inf", kCases[5].c_str(), ":3:9: column 'roll': value is not finite"},
                      BadLog{"time repeats", kCases[6].c_str(), ":3:1: column 't': time 0 does not increase"},
                      BadLog{"time goes back", kCases[7].c_str(), ":3:1: column 't'"},
                      BadLog{"too few fields", kCases[8].c_str(), ":3:10: expected 11 fields as in the header, found 10"},
                      BadLog{"too many fields", kCases[9].c_str(), ":3:11: expected 11 fields as in the header, found 12"},
                      BadLog{"empty required cell", kCases[10].c_str(), ":3:6: column 'vx': empty cell"},
                      BadLog{"command out of range", kCases[11].c_str(), ":3:2: column 'u_vx': command outside [-1, 1]"},
                      BadLog{"partial group", kCases[12].c_str(), ":1: missing column 'vis_y'"},
                      BadLog{"partial cells", kCases[13].c_str(), ":2:14: column 'vis_y': empty while other columns"},
                      BadLog{"fix from the future", kCases[14].c_str(), ":2:12: column 'vis_t': capture time after"},
                      BadLog{"duplicate column", kCases[15].c_str(), ":1:2: column 't' appears twice"},
                      BadLog{"empty column name", kCases[16].c_str(), ":1:12: empty column name"},
                      BadLog{"blank line inside", kCases[17].c_str(), ":3:1: blank line inside the log"},
                      BadLog{"bad quoting", kCases[18].c_str(), ":2:12: unterminated quoted field"},
                      BadLog{"overflow", kCases[19].c_str(), ":3:8: column 'z': number out of range"},
                      BadLog{"trailing garbage", kCases[20].c_str(), ":3:8: column 'z': not a number: \"1.2.3\""},
                      BadLog{"gt group short", kCases[21].c_str(), ":1: missing column 'gt_yawrate'"},
                      BadLog{"blank header", kCases[22].c_str(), ":1: empty header row"},
                      BadLog{"bad est cell", kCases[23].c_str(), ":2:15: column 'est_yaw': not a number"},
                      BadLog{"heading without fix columns", kCases[24].c_str(), ":1: column 'vis_yaw' without the visual fix's columns"},
                      BadLog{"heading without its fix", kCases[25].c_str(), ":2:15: column 'vis_yaw': a heading on a row without a visual fix"}),
    [](const ::testing::TestParamInfo<BadLog>& i) {
      std::string n = i.param.name;
      for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return n;
    });

TEST(FlightLog, TruthJoinsToTheNearestRowOrSaysWhichRowHasNone) {
  FlightLog flight, truth;
  flight.source = "flight.csv";
  truth.source = "truth.csv";
  truth.groups.gt = true;
  for (int i = 0; i < 10; ++i) {
    LogRow f = make_row(i);
    f.has_gt = false;
    f.t += 1e-6 * (i % 3);  // the wire's rounding of drone time
    flight.rows.push_back(f);
    LogRow t = make_row(i);
    t.gt(kX) = 0.01 * i;
    truth.rows.push_back(t);
  }
  // the truth log may run longer, on both sides
  truth.rows.insert(truth.rows.begin(), make_row(-1));
  truth.rows.push_back(make_row(10));
  const FlightLog j = with_truth(flight, truth, 5e-4);
  ASSERT_EQ(j.rows.size(), 10u);
  EXPECT_TRUE(j.groups.gt);
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(j.rows[static_cast<std::size_t>(i)].has_gt);
    EXPECT_EQ(j.rows[static_cast<std::size_t>(i)].gt(kX), 0.01 * i) << i;
  }
  truth.rows.erase(truth.rows.begin() + 5);  // make_row(4): t = 0.02 s
  try {
    with_truth(flight, truth, 5e-4);
    ADD_FAILURE() << "a row without truth was joined";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "flight.csv: the row at t = 0.020001 s has no row of truth.csv within 0.5 ms");
  }
  truth.groups.gt = false;
  EXPECT_THROW(with_truth(flight, truth, 5e-4), InputError);
}

TEST(FlightLog, LinkColumnsAndEventRowsRoundTrip) {
  TempDir dir;
  FlightLog log;
  log.groups.link = log.groups.event = true;
  for (int i = 0; i < 6; ++i) {
    LogRow r = make_row(i);
    r.has_vis = r.has_gt = r.has_ref = false;
    r.has_link = i != 2;  // a row from a backend without a link: empty cells
    r.seq = 100u + static_cast<std::uint32_t>(i);
    r.t_rx = r.t + 0.0031;
    r.state = i < 4 ? "flying" : "landing";
    log.rows.push_back(r);
  }
  log.events = {{0.0125, "navdata silent: hover"}, {0.5, "end: navdata silent for 2 s"}};
  write_log(dir / "l.csv", log);
  const std::string text = read_text(dir / "l.csv");
  EXPECT_NE(text.find("\n0.0125,,,,,,,,,,,,,,navdata silent: hover\n"), std::string::npos) << text;
  const FlightLog back = read_log(dir / "l.csv");
  EXPECT_TRUE(back.groups.link);
  ASSERT_EQ(back.rows.size(), 6u);  // the event rows are not navdata rows
  EXPECT_EQ(back.rows[1].seq, 101u);
  EXPECT_EQ(back.rows[1].t_rx, 0.005 + 0.0031);
  EXPECT_EQ(back.rows[5].state, "landing");
  EXPECT_FALSE(back.rows[2].has_link);
  EXPECT_TRUE(back.rows[2].state.empty());
  ASSERT_EQ(back.events.size(), 2u);
  EXPECT_EQ(back.events[0].t, 0.0125);
  EXPECT_EQ(back.events[1].text, "end: navdata silent for 2 s");
  // An event row's time is after the row before it, whatever it was given.
  {
    LogWriter w(dir / "e.csv", log.groups);
    w.write(log.rows[0]);
    w.write_event(-1.0, "late");
    w.close();
  }
  EXPECT_EQ(read_log(dir / "e.csv").events.at(0).t, 1e-6);
}

TEST(FlightLog, LinkCellsAreWholeOrEmptyAndSeqIsASequenceNumber) {
  TempDir dir;
  const std::string head = std::string(kHeader) + ",seq,t_rx,state\n";
  const struct {
    const char* row;
    const char* expect;
  } cases[] = {{"0,0,0,0,0,0,0,1,0,0,0,7,0.01,\n", ":2:14: column 'state': empty while seq and t_rx are filled"},
               {"0,0,0,0,0,0,0,1,0,0,0,,,flying\n", ":2:12: column 'seq': empty while state is filled"},
               {"0,0,0,0,0,0,0,1,0,0,0,1.5,0.01,flying\n", ":2:12: column 'seq': not a 32-bit sequence number"},
               {"0,,,,,,,,,,,,,\n", ":2:6: column 'vx': empty cell in a required column"}};
  for (const auto& c : cases) {
    write_text(dir / "b.csv", head + c.row);
    try {
      read_log(dir / "b.csv");
      ADD_FAILURE() << c.row;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
}

TEST(LogTrim, KeepsTheWindowAndTheExcitationWithoutTakeOffAndLanding) {
  FlightLog log;
  log.source = "f.csv";
  log.groups.link = true;
  const char* states[] = {"landed", "taking-off", "taking-off", "flying", "flying", "hovering", "flying", "landing", "landed"};
  for (int i = 0; i < 9; ++i) {
    LogRow r = make_row(i);
    r.u = i == 3 || i == 5 ? Vec4::Zero() : Vec4(0.1, 0, 0, 0);  // commands on the ground too
    r.has_link = true;
    r.state = states[i];
    log.rows.push_back(r);
  }
  log.events = {{0.001, "take-off"}, {0.0299, "pushed"}};
  const FlightLog ex = trim_log(log, {.from_s = {}, .to_s = {}, .excitation_only = true});
  ASSERT_EQ(ex.rows.size(), 3u);  // rows 4-6: from the first to the last commanded airborne row
  EXPECT_EQ(ex.rows.front().t, 0.020);
  EXPECT_EQ(ex.rows.back().t, 0.030);
  ASSERT_EQ(ex.events.size(), 1u);  // the events between the rows kept
  EXPECT_EQ(ex.events[0].text, "pushed");
  const FlightLog w = trim_log(log, {.from_s = 0.01, .to_s = 0.0301});
  EXPECT_EQ(w.rows.size(), 5u);
  EXPECT_EQ(w.events.size(), 1u);
  EXPECT_THROW(trim_log(log, {.from_s = 0.03, .to_s = 0.01}), InputError);
  try {
    trim_log(log, {.from_s = 1.0, .to_s = {}, .excitation_only = false});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f.csv: trim leaves no row in the window");
  }
}

TEST(FlightLog, MissingFileIsAnInputError) {
  EXPECT_THROW(read_log("/nonexistent/dir/x.csv"), InputError);
}

}  // namespace
}  // namespace colibri
