// Capture import: pcap files written here with libpcap (Ethernet/IPv4/UDP frames around datagrams
// the protocol code builds) read back into flight logs; and the log format's empty commands.
#include <gtest/gtest.h>

#include <pcap/pcap.h>

#include <random>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/capture/capture.hpp"
#include "colibri/core/error.hpp"
#include "colibri/ident/identify.hpp"
#include "test_helpers.hpp"

namespace colibri::capture {
using namespace colibri::ardrone;  // the protocol the capture is made of
namespace {

using colibri::testing::TempDir;

// An Ethernet frame with an IPv4/UDP datagram; checksums left zero (the reader does not check them).
std::vector<std::uint8_t> udp_frame(int src_port, int dst_port, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> f(14 + 20 + 8 + payload.size(), 0);
  f[12] = 0x08, f[13] = 0x00;  // IPv4
  const std::size_t ip_len = 20 + 8 + payload.size();
  f[14] = 0x45;
  f[16] = static_cast<std::uint8_t>(ip_len >> 8), f[17] = static_cast<std::uint8_t>(ip_len);
  f[23] = 17;  // UDP
  f[34] = static_cast<std::uint8_t>(src_port >> 8), f[35] = static_cast<std::uint8_t>(src_port);
  f[36] = static_cast<std::uint8_t>(dst_port >> 8), f[37] = static_cast<std::uint8_t>(dst_port);
  const std::size_t udp_len = 8 + payload.size();
  f[38] = static_cast<std::uint8_t>(udp_len >> 8), f[39] = static_cast<std::uint8_t>(udp_len);
  std::copy(payload.begin(), payload.end(), f.begin() + 42);
  return f;
}

class PcapFile {
 public:
  explicit PcapFile(const std::filesystem::path& p) : dead_(pcap_open_dead(DLT_EN10MB, 65535)), dump_(pcap_dump_open(dead_, p.c_str())) {}
  ~PcapFile() {
    pcap_dump_close(dump_);
    pcap_close(dead_);
  }
  void add(double t, const std::vector<std::uint8_t>& frame) {
    pcap_pkthdr h{};
    h.ts.tv_sec = static_cast<time_t>(t);
    h.ts.tv_usec = static_cast<suseconds_t>(std::lround((t - std::floor(t)) * 1e6));
    h.caplen = h.len = static_cast<bpf_u_int32>(frame.size());
    pcap_dump(reinterpret_cast<u_char*>(dump_), &h, frame.data());
  }

 private:
  pcap_t* dead_;
  pcap_dumper_t* dump_;
};

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

// A packet with the drone's clock at drone_t (s; its time option) and the major control state.
std::vector<std::uint8_t> navdata(std::uint32_t seq, double vx_b, double drone_t, std::uint32_t major_state = 3) {
  NavdataContent c;
  c.sequence = seq;
  c.drone_time_s = drone_t;
  c.demo.control_state = major_state << 16;
  NavSample n;
  n.vx_b = vx_b;
  n.z = 1.0;
  n.yaw = 0.25;
  const std::uint32_t state = c.demo.control_state;
  c.demo = demo_from_nav_sample(n);
  c.demo.control_state = state;
  return encode_navdata(c);
}

TEST(Capture, CommandsAndNavdataBecomeALog) {
  TempDir dir;
  const auto path = dir / "session.pcap";
  {
    PcapFile f(path);
    AtEncoder at;
    // The drone's clock 0.005 s a packet; arrivals 0-2 ms after it.
    f.add(1000.000, udp_frame(5554, 5554, navdata(1, 0.1, 0.000)));
    f.add(1000.002, udp_frame(40000, 5556, bytes(at.pcmd(pcmd_from_command(Vec4(0.5, -0.2, 0.1, 0.3)), false))));
    f.add(1000.005, udp_frame(5554, 5554, navdata(2, 0.2, 0.005)));
    f.add(1000.006, udp_frame(5554, 5554, navdata(2, 0.2, 0.005)));  // duplicate
    f.add(1000.007, std::vector<std::uint8_t>(60, 0));                 // not IPv4
    f.add(1000.011, udp_frame(40000, 5556, bytes(at.pcmd({}, true) + "AT*PCMD=oops\r")));
    f.add(1000.017, udp_frame(5554, 5554, navdata(4, 0.4, 0.015)));  // 3 lost
    std::vector<std::uint8_t> bad = navdata(5, 0.5, 0.020);
    bad[30] ^= 1;  // checksum no longer matches
    f.add(1000.020, udp_frame(5554, 5554, bad));
    f.add(1000.026, udp_frame(5554, 5554, navdata(6, 0.6, 0.025, 2)));
  }
  const ImportedCapture c = import_capture(path.string());
  ASSERT_EQ(c.log.rows.size(), 4u);
  EXPECT_EQ(c.stats.frames, 9u);
  EXPECT_EQ(c.stats.other, 1u);
  EXPECT_EQ(c.stats.navdata_rejected, 1u);
  EXPECT_NE(c.stats.first_rejection.find("does not match"), std::string::npos);
  EXPECT_EQ(c.stats.sequence.duplicates, 1u);
  EXPECT_EQ(c.stats.sequence.lost, 2u);  // 3 and 5 (5 arrived, but rejected)
  EXPECT_EQ(c.stats.pcmd, 2u);
  EXPECT_EQ(c.stats.at_errors, 1u);
  EXPECT_TRUE(c.stats.drone_clock);
  const auto& r = c.log.rows;
  // On the drone's clock: 0.005 s a packet, whenever they arrived; the arrival in t_rx.
  EXPECT_EQ(r[0].t, 0.0);
  EXPECT_EQ(r[1].t, 0.005);
  EXPECT_EQ(r[2].t, 0.015);
  EXPECT_EQ(r[3].t, 0.025);
  EXPECT_EQ(r[2].t_rx, 0.017);
  EXPECT_EQ(r[2].seq, 4u);
  EXPECT_EQ(r[2].state, "flying");
  EXPECT_EQ(r[3].state, "landed");
  EXPECT_NEAR(r[1].nav.vx_b, 0.2, 1e-6);
  EXPECT_NEAR(r[1].nav.yaw, 0.25, 1e-6);
  EXPECT_EQ(r[0].u, Vec4::Zero());  // before the first command
  EXPECT_NEAR(r[1].u(0), 0.5, 1e-7);
  EXPECT_NEAR(r[1].u(1), -0.2, 1e-7);
  EXPECT_NEAR(r[1].u(3), 0.3, 1e-7);
  EXPECT_EQ(r[2].u, Vec4::Zero());  // the hover command, captured at 0.011 s
  EXPECT_TRUE(r[2].has_u);
}

TEST(Capture, ArrivalJitterAndTheClocksWrapStayOutOfTheTimes) {
  TempDir dir;
  const auto path = dir / "jitter.pcap";
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> late(0.0, 0.012);
  {
    PcapFile f(path);
    AtEncoder at;
    // 400 packets 5 ms apart on a drone clock that wraps at 2048 s, 0-12 ms late, one 0.2 s late
    // (Wi-Fi holding packets back); a command every 30 ms, captured when sent.
    double last_arrival = 0.0;
    for (int i = 0; i < 400; ++i) {
      const double d = 2047.0 + 0.005 * i;
      const double arrival = std::max(last_arrival + 1e-6, 5000.0 + 0.005 * i + (i == 150 ? 0.2 : late(rng)));
      last_arrival = arrival;
      if (i % 6 == 0) f.add(5000.0 + 0.005 * i + 0.001, udp_frame(40000, 5556, bytes(at.pcmd(pcmd_from_command(Vec4(i % 12 ? 0.2 : -0.2, 0, 0, 0)), false))));
      f.add(arrival, udp_frame(5554, 5554, navdata(static_cast<std::uint32_t>(i + 1), 0.0, d >= 2048.0 ? d - 2048.0 : d)));
    }
  }
  const ImportedCapture c = import_capture(path.string());
  ASSERT_EQ(c.log.rows.size(), 400u);
  // (to 10 us: the least-delayed packet of each second, which places the clocks, wanders by a few)
  for (std::size_t i = 1; i < c.log.rows.size(); ++i) ASSERT_NEAR(c.log.rows[i].t - c.log.rows[i - 1].t, 0.005, 1e-5) << i;
  // the command sent 1 ms after packet i's moment is in force from packet i + 1 on
  EXPECT_EQ(c.log.rows[0].u(0), 0.0);
  EXPECT_NEAR(c.log.rows[1].u(0), -0.2, 1e-7);
  EXPECT_NEAR(c.log.rows[6].u(0), -0.2, 1e-7);
  EXPECT_NEAR(c.log.rows[7].u(0), 0.2, 1e-7);
  EXPECT_NEAR(c.log.rows[13].u(0), -0.2, 1e-7);
}

TEST(Capture, ACaptureClockThatJumpsAndIsSlewedKeepsTheCommandsWithTheirSamples) {
  // GIVEN 60 s of navdata on the drone's clock, captured on a clock that jumps 1.1 s at 20 s and
  // then runs 0.5 % fast (a laptop's NTP), up to 3 ms late; after each packet a client answers
  // with a command captured 1 ms after it
  TempDir dir;
  const auto path = dir / "slewed.pcap";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> late(0.0, 0.003);
  auto capture_clock = [](double d) { return 100.0 + d + (d < 20.0 ? 0.0 : 1.1 + 0.005 * (d - 20.0)); };
  const int n = 12000;
  {
    PcapFile f(path);
    AtEncoder at;
    for (int i = 0; i < n; ++i) {
      const double d = 0.005 * i, arrival = capture_clock(d) + late(rng);
      f.add(arrival, udp_frame(5554, 5554, navdata(static_cast<std::uint32_t>(i + 1), 0.0, d)));
      if (i % 10 == 0)
        f.add(capture_clock(d) + 0.0031 + 0.001,
              udp_frame(40000, 5556, bytes(at.pcmd(pcmd_from_command(Vec4(((i / 10) % 2) ? 0.3 : -0.3, 0, 0, 0)), false))));
    }
  }
  const ImportedCapture c = import_capture(path.string());
  ASSERT_EQ(c.log.rows.size(), static_cast<std::size_t>(n));
  // THEN away from the jump, every command is in force from the packet after the one it answers
  int wrong = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const double d = 0.005 * i;
    if (std::abs(d - 20.0) < 1.5 || i < 10) continue;
    const int answered = (i / 10) * 10;  // the last command sent, after packet `answered`
    const double expect = i > answered ? (((answered / 10) % 2) ? 0.3 : -0.3) : ((((answered - 10) / 10) % 2) ? 0.3 : -0.3);
    if (std::abs(c.log.rows[static_cast<std::size_t>(i)].u(0) - expect) > 1e-6) ++wrong;
  }
  EXPECT_EQ(wrong, 0);
  // and the drone's 5 ms steps are kept, but for the jump's stretch
  int stretched = 0;
  for (int i = 1; i < n; ++i) stretched += std::abs(c.log.rows[i].t - c.log.rows[i - 1].t - 0.005) > 1e-4 ? 1 : 0;
  EXPECT_LE(stretched, 200 * 2);
}

TEST(Capture, NavdataOnlyImportsWithEmptyCommandsWhichIdentRefuses) {
  TempDir dir;
  const auto path = dir / "navonly.pcap";
  {
    PcapFile f(path);
    for (std::uint32_t i = 0; i < 50; ++i) f.add(5.0 + 0.005 * i, udp_frame(5554, 5554, navdata(i + 1, 0.01 * i, 0.005 * i)));
  }
  const ImportedCapture c = import_capture(path.string());
  ASSERT_EQ(c.log.rows.size(), 50u);
  for (const LogRow& r : c.log.rows) EXPECT_FALSE(r.has_u);
  // written and read back: the u_* cells are empty, not zero
  write_log(dir / "navonly.csv", c.log);
  const std::string text = colibri::testing::read_text(dir / "navonly.csv");
  EXPECT_NE(text.find("\n0,,,,,"), std::string::npos) << text.substr(0, 200);
  const FlightLog back = read_log(dir / "navonly.csv");
  EXPECT_FALSE(back.rows[7].has_u);
  try {
    ident::identify({back}, ident::IdentOptions{});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("navonly.csv: no data row has a command"), std::string::npos) << e.what();
  }
}

TEST(Capture, UnreadableOrEmptyCapturesNameTheFile) {
  TempDir dir;
  colibri::testing::write_text(dir / "junk.pcap", "not a capture");
  try {
    import_capture((dir / "junk.pcap").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.pcap: cannot read the capture"), std::string::npos) << e.what();
  }
  { PcapFile f(dir / "empty.pcap"); }
  try {
    import_capture((dir / "empty.pcap").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.pcap: no navdata sample"), std::string::npos) << e.what();
  }
}

TEST(FlightLogCommands, PartlyEmptyCommandsAreAnError) {
  TempDir dir;
  colibri::testing::write_text(dir / "p.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0.1,,0,0,0,0,1,0,0,0\n");
  try {
    read_log(dir / "p.csv");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("p.csv:2:3: column 'u_vy': empty while other command columns are filled"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace colibri::capture
