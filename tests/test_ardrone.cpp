// The AR.Drone 2.0 protocol: AT command text byte for byte, and the navdata, PaVE and H.264
// decoders against real captures (../shared/fixtures/ardrone; values from its README's oracle).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <utility>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/ardrone/navdata.hpp"
#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/error.hpp"
#include "test_helpers.hpp"

namespace colibri::ardrone {
namespace {

std::vector<std::uint8_t> fixture(const std::string& rel) {
  const auto dir = colibri::testing::fixtures_dir();
  if (dir.empty()) return {};
  std::ifstream in(dir / rel, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The decoder's error for a packet ("no error" when it decodes).
std::string decode_error(const std::vector<std::uint8_t>& b) {
  try {
    decode_navdata(b);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

#define REQUIRE_FIXTURE(bytes, rel)                                                                         \
  const std::vector<std::uint8_t> bytes = fixture(rel);                                                     \
  if (bytes.empty()) GTEST_SKIP() << "fixture " << rel << " not found under " << COLIBRI_FIXTURES_DIR \
                                  << ": real-capture check skipped"

TEST(AtCommands, FloatsTravelAsTheIntOfTheirBits) {
  EXPECT_EQ(float_bits(-0.8f), -1085485875);
  EXPECT_EQ(float_bits(0.8f), 1061997773);
  EXPECT_EQ(float_bits(0.0f), 0);
  EXPECT_EQ(float_bits(1.0f), 1065353216);
}

TEST(AtCommands, TextIsByteExactWithIncreasingSequenceNumbers) {
  AtEncoder at;
  EXPECT_EQ(at.ref(true), "AT*REF=1,290718208\r");   // take off: 0x11540200
  EXPECT_EQ(at.ref(false), "AT*REF=2,290717696\r");  // land: the base bits alone
  EXPECT_EQ(at.ref(false, true), "AT*REF=3,290717952\r");  // emergency toggle
  Pcmd p;
  p.roll = -0.8f;
  p.pitch = 0.5f;
  p.gaz = 0.0f;
  p.yaw = 1.0f;
  EXPECT_EQ(at.pcmd(p, false), "AT*PCMD=4,1,-1085485875,1056964608,0,1065353216\r");
  EXPECT_EQ(at.pcmd(p, true), "AT*PCMD=5,0,0,0,0,0\r");
  EXPECT_EQ(at.pcmd_mag(p, false, -0.8f, 0.5f), "AT*PCMD_MAG=6,1,-1085485875,1056964608,0,1065353216,-1085485875,1056964608\r");
  EXPECT_EQ(at.ftrim(), "AT*FTRIM=7\r");
  EXPECT_EQ(at.config_ids("ad1efdac", "2daf4be8", "b0e3a4a6"), "AT*CONFIG_IDS=8,\"ad1efdac\",\"2daf4be8\",\"b0e3a4a6\"\r");
  EXPECT_EQ(at.config("general:navdata_demo", "FALSE"), "AT*CONFIG=9,\"general:navdata_demo\",\"FALSE\"\r");
  EXPECT_EQ(at.comwdg(), "AT*COMWDG=10\r");
  EXPECT_EQ(at.ctrl(5), "AT*CTRL=11,5,0\r");
  EXPECT_EQ(at.sync(4242), "AT*COLIBRI_SYNC=12,4242\r");
  EXPECT_EQ(at.next_sequence(), 13u);
  EXPECT_THROW(at.config("a\"b", "c"), InputError);
}

TEST(AtCommands, CommandsMapToTheFirmwareSignsAndBack) {
  // colibri: u_vx forward, u_vy left, u_z up, u_yaw counter-clockwise; the wire: nose-down pitch is
  // negative, left roll negative, counter-clockwise yaw negative
  const Pcmd p = pcmd_from_command(Vec4(0.5, 0.25, -0.3, 0.7));
  EXPECT_FLOAT_EQ(p.pitch, -0.5f);
  EXPECT_FLOAT_EQ(p.roll, -0.25f);
  EXPECT_FLOAT_EQ(p.gaz, -0.3f);
  EXPECT_FLOAT_EQ(p.yaw, -0.7f);
  const Vec4 back = command_from_pcmd(p);
  EXPECT_NEAR(back(0), 0.5, 1e-7);
  EXPECT_NEAR(back(3), 0.7, 1e-7);
  EXPECT_FLOAT_EQ(pcmd_from_command(Vec4(3, 0, 0, 0)).pitch, -1.0f);  // clamped
}

TEST(AtCommands, DatagramsHoldWholeCommandsUpTo1024Bytes) {
  AtEncoder at;
  std::vector<std::string> cmds;
  for (int i = 0; i < 60; ++i) cmds.push_back(at.pcmd(pcmd_from_command(Vec4(-0.8, 0.8, -0.8, 0.8)), false));
  const auto d = pack_datagrams(cmds);
  ASSERT_GE(d.size(), 2u);
  std::string joined;
  for (const auto& s : d) {
    EXPECT_LE(s.size(), kMaxAtDatagram);
    EXPECT_EQ(s.back(), '\r');
    joined += s;
  }
  std::string all;
  for (const auto& c : cmds) all += c;
  EXPECT_EQ(joined, all);
  EXPECT_GT(d.front().size() + cmds[0].size(), kMaxAtDatagram);  // full before the next one
  EXPECT_THROW(pack_datagrams({std::string(1025, 'x')}), InputError);
}

TEST(AtCommands, TheDroneRunsOnlyIncreasingSequenceNumbersAndOneRestarts) {
  AtSequence s;
  EXPECT_TRUE(s.accept(5));   // the first one seen
  EXPECT_TRUE(s.accept(6));
  EXPECT_FALSE(s.accept(6));  // a duplicate
  EXPECT_FALSE(s.accept(4));  // late
  EXPECT_TRUE(s.accept(9));   // gaps are fine (lost datagrams)
  EXPECT_TRUE(s.accept(1));   // a client starting again
  EXPECT_TRUE(s.accept(2));   // below the old count, above the new one
  EXPECT_FALSE(s.accept(2));
}

TEST(AtCommands, TheDronesSideParsesWhatTheEncoderWrote) {
  AtEncoder at(100);
  std::string d = at.ref(true);  // one statement each: the order of + operands is unspecified
  d += at.pcmd(pcmd_from_command(Vec4(0.5, -0.25, 0.1, -0.8)), false);
  d += at.config("control:altitude_max", "3000");
  d += at.pcmd({}, true);
  d += at.comwdg();
  const AtParse r = parse_at(d);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front();
  ASSERT_EQ(r.commands.size(), 5u);
  EXPECT_EQ(r.commands[0].name, "REF");
  EXPECT_EQ(r.commands[0].sequence, 100u);
  EXPECT_EQ(static_cast<std::uint32_t>(r.commands[0].int_arg(0)), kRefBase | kRefTakeOff);
  const PcmdCommand p = read_pcmd(r.commands[1]);
  EXPECT_FALSE(p.hover);
  EXPECT_EQ(p.p.pitch, -0.5f);
  EXPECT_EQ(p.p.roll, 0.25f);
  EXPECT_EQ(p.p.gaz, 0.1f);
  EXPECT_EQ(p.p.yaw, 0.8f);
  EXPECT_EQ(r.commands[2].args, (std::vector<std::string>{"control:altitude_max", "3000"}));
  EXPECT_TRUE(read_pcmd(r.commands[3]).hover);
  EXPECT_EQ(r.commands[4].name, "COMWDG");
  EXPECT_EQ(r.commands[4].sequence, 104u);
}

TEST(AtCommands, MalformedCommandsAreReportedAndTheRestKept) {
  const AtParse r = parse_at("AT*REF=x,1\rjunkAT*PCMD=7,1,2\rAT*CONFIG=8,\"a\"b\rAT*COMWDG=9\rAT*REF=10");
  ASSERT_EQ(r.commands.size(), 2u);
  EXPECT_EQ(r.commands[0].name, "PCMD");
  EXPECT_EQ(r.commands[1].name, "COMWDG");
  ASSERT_EQ(r.errors.size(), 4u);
  EXPECT_NE(r.errors[0].find("byte 0: sequence number 'x'"), std::string::npos) << r.errors[0];
  EXPECT_NE(r.errors[1].find("4 bytes before AT*"), std::string::npos) << r.errors[1];
  EXPECT_NE(r.errors[2].find("text after a quoted argument"), std::string::npos) << r.errors[2];
  EXPECT_NE(r.errors[3].find("without its carriage return"), std::string::npos) << r.errors[3];
  EXPECT_THROW(read_pcmd(r.commands[0]), InputError);  // too few arguments
}

TEST(Navdata, RealPacketDecodesToTheOracle) {
  REQUIRE_FIXTURE(b, "navdata/node-ar-drone_navdata_2012.bin");
  ASSERT_EQ(b.size(), 1916u);
  const NavdataPacket p = decode_navdata(b);
  EXPECT_EQ(p.state, 1333788880u);
  EXPECT_EQ(p.sequence, 300711u);
  EXPECT_EQ(p.vision_flag, 1u);
  ASSERT_EQ(p.tags.size(), 29u);
  for (std::uint16_t i = 0; i <= 27; ++i) EXPECT_EQ(p.tags[i], i);
  EXPECT_EQ(p.tags.back(), 0xFFFF);
  EXPECT_EQ(p.checksum, 36358u);
  EXPECT_FALSE(p.has(kStateFlying));
  EXPECT_FALSE(p.has(kStateNavdataDemo));
  EXPECT_FALSE(p.has(kStateBootstrap));
  EXPECT_TRUE(p.has(kStateComWatchdog));
  EXPECT_FALSE(p.has(kStateEmergency));
  EXPECT_FALSE(p.has(kStateLowBattery));
  ASSERT_TRUE(p.demo);
  EXPECT_EQ(p.demo->control_state, 131072u);
  EXPECT_EQ(p.demo->control_state >> 16, 2u);  // LANDED
  EXPECT_EQ(p.demo->battery_percent, 50u);
  EXPECT_EQ(p.demo->theta_mdeg, 2974.0f);
  EXPECT_EQ(p.demo->phi_mdeg, 550.0f);
  EXPECT_EQ(p.demo->psi_mdeg, 1933.0f);
  EXPECT_EQ(p.demo->altitude_mm, 0);
  EXPECT_EQ(p.demo->vx_mm_s, 0.0585307739675045f);
  EXPECT_EQ(p.demo->vy_mm_s, -0.8817979097366333f);
  EXPECT_EQ(p.demo->vz_mm_s, 0.0f);
  EXPECT_EQ(p.demo->num_frames, 0u);  // the firmware leaves the frame index unused
  ASSERT_TRUE(p.drone_time_s);
  EXPECT_NEAR(*p.drone_time_s, 362.979125, 1e-9);
  ASSERT_TRUE(p.battery_mv);
  EXPECT_EQ(*p.battery_mv, 11686u);
}

TEST(Navdata, RealPacketInColibrisFrame) {
  REQUIRE_FIXTURE(b, "navdata/node-ar-drone_navdata_2012.bin");
  const NavSample n = to_nav_sample(*decode_navdata(b).demo, 2.5);
  const double mdeg = M_PI / 180000.0;
  EXPECT_EQ(n.t, 2.5);
  EXPECT_NEAR(n.pitch, -2974 * mdeg, 1e-12);  // nose up on the drone's scale: negative here
  EXPECT_NEAR(n.roll, 550 * mdeg, 1e-12);
  EXPECT_NEAR(n.yaw, -1933 * mdeg, 1e-12);    // clockwise there, counter-clockwise here
  EXPECT_NEAR(n.vx_b, 0.0585307739675045e-3, 1e-12);
  EXPECT_NEAR(n.vy_b, 0.8817979097366333e-3, 1e-12);  // y right there, y left here
  EXPECT_EQ(n.z, 0.0);
}

TEST(Navdata, ASplicedOptionIsSkippedAndAnyChangedByteRejected) {
  REQUIRE_FIXTURE(b, "navdata/node-ar-drone_navdata.bin");
  ASSERT_EQ(b.size(), 2120u);
  const NavdataPacket p = decode_navdata(b);
  EXPECT_EQ(p.checksum, 46179u);
  EXPECT_EQ(p.tags.size(), 29u);
  EXPECT_EQ(p.demo->battery_percent, 50u);
  EXPECT_EQ(*p.battery_mv, 11686u);
  // one more at byte 20 (inside the demo option) and the sum no longer matches
  std::vector<std::uint8_t> c = fixture("navdata/node-ar-drone_navdata_2012.bin");
  c[20] += 1;
  EXPECT_EQ(navdata_byte_sum(c, 1916 - 8), 36359u);
  EXPECT_NE(decode_error(c).find("checksum 36358 does not match the byte sum 36359"), std::string::npos) << decode_error(c);
}

TEST(Navdata, BadChecksumPacketIsRejected) {
  REQUIRE_FIXTURE(b, "navdata/uav-pilot_demo_packet_badchecksum.bin");
  EXPECT_NE(decode_error(b).find("checksum 6944 does not match"), std::string::npos) << decode_error(b);
}

TEST(Navdata, MalformedPacketsNameTheirByte) {
  std::vector<std::uint8_t> b = {0x88, 0x77, 0x66, 0x55, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  const auto msg = decode_error;
  EXPECT_NE(msg(b).find("byte 16: no checksum option"), std::string::npos) << msg(b);
  b.insert(b.end(), {0, 0, 200, 0});  // a demo option of 200 bytes in a 20-byte packet
  EXPECT_NE(msg(b).find("byte 16: option 0 of 200 bytes runs past the end"), std::string::npos) << msg(b);
  b[16 + 2] = 2;  // size 2 < 4
  EXPECT_NE(msg(b).find("size 2"), std::string::npos) << msg(b);
  EXPECT_NE(msg({1, 2, 3}).find("shorter than its 16-byte header"), std::string::npos);
  std::vector<std::uint8_t> wrong(b);
  wrong[0] = 0;
  EXPECT_NE(msg(wrong).find("header is not 0x55667788"), std::string::npos);
}

TEST(Navdata, EncodedPacketsDecodeToWhatWentIn) {
  NavdataContent c;
  c.state = kStateFlying | kStateLowBattery;
  c.sequence = 4242;
  c.drone_time_s = 362.979125;
  c.battery_mv = 11100;
  NavSample n;
  n.vx_b = 0.31, n.vy_b = -0.12, n.z = 1.234, n.roll = 0.05, n.pitch = -0.02, n.yaw = 2.9;
  c.demo = demo_from_nav_sample(n);
  c.demo.battery_percent = 14;
  c.demo.num_frames = 1234567;
  const std::vector<std::uint8_t> b = encode_navdata(c);
  const NavdataPacket p = decode_navdata(b);
  EXPECT_EQ(p.size, b.size());
  EXPECT_EQ(p.sequence, 4242u);
  EXPECT_TRUE(p.has(kStateLowBattery));
  EXPECT_NEAR(*p.drone_time_s, 362.979125, 1e-9);
  EXPECT_EQ(*p.battery_mv, 11100u);
  EXPECT_EQ(p.demo->battery_percent, 14u);
  EXPECT_EQ(p.demo->num_frames, 1234567u);
  const NavSample m = to_nav_sample(*p.demo, 0.0);
  EXPECT_NEAR(m.vx_b, 0.31, 1e-6);
  EXPECT_NEAR(m.vy_b, -0.12, 1e-6);
  EXPECT_NEAR(m.z, 1.234, 1e-9);
  EXPECT_NEAR(m.roll, 0.05, 1e-6);
  EXPECT_NEAR(m.pitch, -0.02, 1e-6);
  EXPECT_NEAR(m.yaw, 2.9, 1e-6);
  // a changed byte breaks the checksum; fixing it makes the packet whole again
  std::vector<std::uint8_t> d = b;
  d[30] ^= 0x40;
  EXPECT_THROW(decode_navdata(d), InputError);
  EXPECT_TRUE(fix_navdata_checksum(d));
  EXPECT_NO_THROW(decode_navdata(d));
  d[18] = 0xFF;  // the demo option's size now runs past the end
  EXPECT_FALSE(fix_navdata_checksum(d));
}

TEST(Navdata, SequenceTrackerCountsLossReorderingAndDuplicates) {
  SequenceTracker t;
  EXPECT_TRUE(t.accept(10));
  EXPECT_TRUE(t.accept(11));
  EXPECT_TRUE(t.accept(14));   // 12 and 13 missing
  EXPECT_FALSE(t.accept(12));  // late: 12 was not lost after all, but is too old to use
  EXPECT_FALSE(t.accept(14));  // duplicate
  EXPECT_TRUE(t.accept(15));
  EXPECT_EQ(t.stats().received, 6u);
  EXPECT_EQ(t.stats().lost, 1u);
  EXPECT_EQ(t.stats().late, 1u);
  EXPECT_EQ(t.stats().duplicates, 1u);
}

TEST(Navdata, AStrayNumberFarAheadDoesNotLockTheRunOut) {
  SequenceTracker t;
  for (std::uint32_t s = 100; s < 110; ++s) EXPECT_TRUE(t.accept(s));
  EXPECT_FALSE(t.accept(100 + 295700));  // forged, or a byte flipped in the number
  for (std::uint32_t s = 110; s < 120; ++s) EXPECT_TRUE(t.accept(s)) << s;
  EXPECT_EQ(t.stats().off_run, 1u);
  EXPECT_EQ(t.stats().resyncs, 0u);
  EXPECT_EQ(t.stats().lost, 0u);
}

TEST(Navdata, ADroneCountingFromOneAgainIsTakenUpAfterThreePackets) {
  SequenceTracker t;
  for (std::uint32_t s = 5000; s < 5010; ++s) EXPECT_TRUE(t.accept(s));
  // rebooted: 1, 2 held back as a candidate run, 3 confirms it
  EXPECT_FALSE(t.accept(1));
  EXPECT_FALSE(t.accept(2));
  EXPECT_TRUE(t.accept(3));
  EXPECT_TRUE(t.accept(4));
  EXPECT_FALSE(t.accept(5009));  // the old run's straggler: off the new one
  EXPECT_EQ(t.stats().resyncs, 1u);
  EXPECT_EQ(t.stats().off_run, 3u);
  EXPECT_EQ(t.stats().late, 0u);
}

TEST(Pave, SixtyFourByteHeadersToTheOracle) {
  REQUIRE_FIXTURE(b, "video/node-ar-drone_pave64.bin");
  const PaveSplit s = split_pave(b);
  ASSERT_EQ(s.frames.size(), 20u);
  EXPECT_EQ(s.stats.skipped_bytes, 0u);
  EXPECT_EQ(s.truncated_tail, 0u);
  const PaveFrame& f = s.frames[0];
  EXPECT_EQ(f.header_size, 64);
  EXPECT_EQ(f.codec, kPaveCodecH264);
  EXPECT_EQ(f.payload_size, 2632u);
  EXPECT_EQ(f.payload.size(), 2632u);
  EXPECT_EQ(f.encoded_width, 640);
  EXPECT_EQ(f.encoded_height, 368);
  EXPECT_EQ(f.display_width, 640);
  EXPECT_EQ(f.display_height, 360);
  EXPECT_EQ(f.frame_number, 17368u);
  EXPECT_EQ(f.timestamp_ms, 1792570814u);
  EXPECT_EQ(f.frame_type, 3);
  EXPECT_EQ(f.stream_byte_position, 72366960u);
  EXPECT_EQ(f.stream_id, 5);
  EXPECT_EQ(f.header1_size, 0);
  EXPECT_EQ(f.header2_size, 0);
  EXPECT_EQ(f.advertised_size, 2632u);
}

TEST(Pave, SixtyEightByteHeadersToTheOracleFedInSmallPieces) {
  REQUIRE_FIXTURE(b, "video/node-ar-drone_pave68.bin");
  // a TCP stream arrives in pieces of any size: 7 bytes at a time here
  PaveParser p;
  std::vector<PaveFrame> frames;
  for (std::size_t i = 0; i < b.size(); i += 7) {
    p.feed(std::span<const std::uint8_t>(b).subspan(i, std::min<std::size_t>(7, b.size() - i)));
    while (auto f = p.next()) frames.push_back(std::move(*f));
  }
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(p.pending(), 0u);
  const PaveFrame& f = frames[0];
  EXPECT_EQ(f.header_size, 68);
  EXPECT_EQ(f.payload_size, 10180u);
  EXPECT_EQ(f.frame_number, 245401u);
  EXPECT_EQ(f.timestamp_ms, 8015353u);
  EXPECT_EQ(f.frame_type, kPaveFrameIdr);
  EXPECT_EQ(f.stream_byte_position, 1009151980u);
  EXPECT_EQ(f.stream_id, 1);
  EXPECT_EQ(f.header1_size, 14);
  EXPECT_EQ(f.header2_size, 10);
  EXPECT_EQ(f.advertised_size, 10180u);
  EXPECT_EQ(split_pave(b).frames[4].payload, frames[4].payload);
}

TEST(Pave, BadHeaderStreamResynchronisesAndReportsTheRest) {
  REQUIRE_FIXTURE(b, "video/uav-pilot_stream_bad_pave.bin");
  ASSERT_EQ(b.size(), 102400u);
  const PaveSplit s = split_pave(b);
  EXPECT_EQ(s.frames.size(), 23u);
  EXPECT_EQ(s.stats.skipped_bytes, 2636u);
  EXPECT_EQ(s.truncated_tail, 273u);
  for (std::size_t i = 1; i < s.frames.size(); ++i) EXPECT_GT(s.frames[i].frame_number, s.frames[i - 1].frame_number);
}

TEST(Pave, ImpossibleHeaderFieldsAreSkippedNotTrusted) {
  // "PaVE" with a 4 GB payload, then a real frame: the first is garbage, the second is found
  std::vector<std::uint8_t> b = {'P', 'a', 'V', 'E', 2, 4, 64, 0, 0xFF, 0xFF, 0xFF, 0xFF};
  b.resize(70, 0);
  std::vector<std::uint8_t> good(64, 0);
  good[0] = 'P', good[1] = 'a', good[2] = 'V', good[3] = 'E', good[4] = 2, good[5] = 4, good[6] = 64, good[8] = 3;
  good.insert(good.end(), {1, 2, 3});
  b.insert(b.end(), good.begin(), good.end());
  const PaveSplit s = split_pave(b);
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_EQ(s.frames[0].payload, (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(s.stats.bad_headers, 1u);
  EXPECT_EQ(s.stats.skipped_bytes, 70u);
}

TEST(Video, RealCaptureDecodesTo56ImagesOf640x360) {
  REQUIRE_FIXTURE(b, "video/python-ardrone_tcp5555.capture");
  ASSERT_EQ(b.size(), 234860u);
  const PaveSplit s = split_pave(b);
  ASSERT_EQ(s.frames.size(), 56u);
  EXPECT_EQ(s.frames.front().frame_number, 190195u);
  EXPECT_EQ(s.frames.back().frame_number, 190250u);
  EXPECT_EQ(s.frames.front().timestamp_ms, 6215152u);
  EXPECT_EQ(s.frames.back().timestamp_ms, 6216945u);
  EXPECT_EQ(s.frames.front().frame_type, kPaveFrameIdr);
  H264Decoder dec;
  std::vector<VideoImage> images;
  for (std::size_t i = 0; i < s.frames.size(); ++i)
    if (auto img = dec.decode(s.frames[i], 0.032 * static_cast<double>(i))) images.push_back(std::move(*img));
  for (auto& img : dec.flush()) images.push_back(std::move(img));
  ASSERT_EQ(images.size(), 56u);
  EXPECT_EQ(dec.errors(), 0u);
  std::set<std::uint32_t> numbers;
  for (const VideoImage& img : images) {
    EXPECT_EQ(img.bgr.cols, 640);
    EXPECT_EQ(img.bgr.rows, 360);
    EXPECT_EQ(img.bgr.type(), CV_8UC3);
    numbers.insert(img.frame_number);
  }
  EXPECT_EQ(numbers.size(), 56u);  // each picture stamped with its own frame
  EXPECT_EQ(images[10].timestamp_ms, s.frames[10].timestamp_ms);
  EXPECT_DOUBLE_EQ(images[10].arrival_s, 0.32);
  // a real picture, not a grey frame: an indoor wall has texture
  cv::Scalar mean, sd;
  cv::meanStdDev(images[30].bgr, mean, sd);
  EXPECT_GT(sd[0], 5.0);
}

// An hour of 200 Hz navdata from a drone whose clock runs `ppm` slow (negative: fast) against the
// ground's, 1 ms of delay plus up to 3 ms of jitter (one packet in ten at the least delay). Returns
// the largest error of the mapped time against the send time plus the least delay, after 1 s, for
// ClockOffset and for a plain running minimum.
std::pair<double, double> map_an_hour(double ppm) {
  ClockOffset follower;
  double running_min = 1e300, worst = 0.0, worst_min = 0.0;
  std::uint64_t lcg = 12345;
  for (int i = 0; i < 200 * 3600; ++i) {
    const double sent = 0.005 * i;                  // s, ground clock
    const double drone = 100.0 + sent * (1.0 - ppm * 1e-6);
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    const double jitter = i % 10 == 0 ? 0.0 : 0.003 * static_cast<double>(lcg >> 11) / 9007199254740992.0;
    const double arrival = sent + 0.001 + jitter;
    const double offset = follower.update(arrival, drone);
    running_min = std::min(running_min, arrival - drone);
    if (sent < 1.0) continue;
    worst = std::max(worst, std::abs(drone + offset - (sent + 0.001)));
    worst_min = std::max(worst_min, std::abs(drone + running_min - (sent + 0.001)));
  }
  return {worst, worst_min};
}

TEST(ClockOffset, FollowsADroneClockThatDriftsWithoutTakingTheJitter) {
  // A drone clock 100 ppm slow: a running minimum ends 0.36 s behind, the follower within 1 ms.
  const auto [slow, slow_min] = map_an_hour(100.0);
  EXPECT_LT(slow, 1e-3);
  EXPECT_GT(slow_min, 0.3);
  // 100 ppm fast, and none: both follow, and the jitter never pulls the follower up.
  EXPECT_LT(map_an_hour(-100.0).first, 1e-3);
  EXPECT_LT(map_an_hour(0.0).first, 2e-4);
}

}  // namespace
}  // namespace colibri::ardrone
