// Navdata decoding (navdata.hpp). Hand-written: no Debian library reads the AR.Drone's navdata.
#include "colibri/ardrone/navdata.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <type_traits>
#include <sstream>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"

namespace colibri::ardrone {

namespace {

constexpr double kMilliDegree = M_PI / 180000.0;  // rad

// Little-endian reads (the drone's byte order, whatever the host's) at an offset already checked.
template <class T>
T read_le(std::span<const std::uint8_t> b, std::size_t at) {
  static_assert(sizeof(T) == 2 || sizeof(T) == 4);
  using U = std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint32_t>;
  U v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<U>(v | (static_cast<U>(b[at + i]) << (8 * i)));
  return std::bit_cast<T>(v);
}

[[noreturn]] void bad(const std::string& what, std::size_t at) {
  throw InputError("navdata packet, byte " + std::to_string(at) + ": " + what);
}

}  // namespace

std::uint32_t navdata_byte_sum(std::span<const std::uint8_t> bytes, std::size_t checksum_offset) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < checksum_offset && i < bytes.size(); ++i) sum += bytes[i];
  return sum;
}

NavdataPacket decode_navdata(std::span<const std::uint8_t> b) {
  if (b.size() < 16) bad("packet of " + std::to_string(b.size()) + " bytes is shorter than its 16-byte header", 0);
  if (read_le<std::uint32_t>(b, 0) != kNavdataHeader) bad("header is not 0x55667788", 0);
  NavdataPacket p;
  p.state = read_le<std::uint32_t>(b, 4);
  p.sequence = read_le<std::uint32_t>(b, 8);
  p.vision_flag = read_le<std::uint32_t>(b, 12);
  std::size_t at = 16;
  for (;;) {
    if (at + 4 > b.size()) bad("no checksum option before the end of the packet", at);
    const auto tag = read_le<std::uint16_t>(b, at);
    const auto size = read_le<std::uint16_t>(b, at + 2);
    if (size < 4) bad("option " + std::to_string(tag) + " has size " + std::to_string(size) + " (< 4)", at);
    if (at + size > b.size()) bad("option " + std::to_string(tag) + " of " + std::to_string(size) + " bytes runs past the end", at);
    p.tags.push_back(tag);
    if (tag == kTagChecksum) {
      if (size < 8) bad("checksum option of " + std::to_string(size) + " bytes (< 8)", at);
      p.checksum = read_le<std::uint32_t>(b, at + 4);
      const std::uint32_t sum = navdata_byte_sum(b, at);
      if (sum != p.checksum)
        bad("checksum " + std::to_string(p.checksum) + " does not match the byte sum " + std::to_string(sum), at);
      p.size = at + size;
      return p;
    }
    if (tag == kTagDemo) {
      if (size < 4 + 36) bad("demo option of " + std::to_string(size) + " bytes (< 40)", at);
      DemoRaw d;
      d.control_state = read_le<std::uint32_t>(b, at + 4);
      d.battery_percent = read_le<std::uint32_t>(b, at + 8);
      d.theta_mdeg = read_le<float>(b, at + 12);
      d.phi_mdeg = read_le<float>(b, at + 16);
      d.psi_mdeg = read_le<float>(b, at + 20);
      d.altitude_mm = read_le<std::int32_t>(b, at + 24);
      d.vx_mm_s = read_le<float>(b, at + 28);
      d.vy_mm_s = read_le<float>(b, at + 32);
      d.vz_mm_s = read_le<float>(b, at + 36);
      if (size >= 4 + 40) d.num_frames = read_le<std::uint32_t>(b, at + 40);
      p.demo = d;
    } else if (tag == kTagTime) {
      if (size < 8) bad("time option of " + std::to_string(size) + " bytes (< 8)", at);
      const auto raw = read_le<std::uint32_t>(b, at + 4);
      p.drone_time_s = static_cast<double>(raw >> 21) + static_cast<double>(raw & 0x1FFFFFu) * 1e-6;
    } else if (tag == kTagRawMeasures) {
      // uint16 accs[3], int16 gyros[3], int16 gyros_110[2], then uint32 vbat_raw (mV)
      if (size < 24) bad("raw measures option of " + std::to_string(size) + " bytes (< 24)", at);
      p.battery_mv = read_le<std::uint32_t>(b, at + 20);
    }
    at += size;
  }
}

NavSample to_nav_sample(const DemoRaw& d, double t) {
  NavSample n;
  n.t = t;
  n.vx_b = 1e-3 * static_cast<double>(d.vx_mm_s);
  n.vy_b = -1e-3 * static_cast<double>(d.vy_mm_s);
  n.z = 1e-3 * static_cast<double>(d.altitude_mm);
  n.roll = kMilliDegree * static_cast<double>(d.phi_mdeg);
  n.pitch = -kMilliDegree * static_cast<double>(d.theta_mdeg);
  n.yaw = wrap_angle(-kMilliDegree * static_cast<double>(d.psi_mdeg));
  return n;
}

namespace {
template <class T>
void put_le(std::vector<std::uint8_t>& b, T v) {
  using U = std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint32_t>;
  const U u = std::bit_cast<U>(v);
  for (std::size_t i = 0; i < sizeof(T); ++i) b.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
}
void put_option_header(std::vector<std::uint8_t>& b, std::uint16_t tag, std::uint16_t size) {
  put_le(b, tag);
  put_le(b, size);
}
}  // namespace

std::vector<std::uint8_t> encode_navdata(const NavdataContent& c) {
  std::vector<std::uint8_t> b;
  b.reserve(256);
  put_le(b, kNavdataHeader);
  put_le(b, c.state);
  put_le(b, c.sequence);
  put_le(b, c.vision_flag);
  // demo: 148 bytes, the fields read here then the detection and camera matrices (zero)
  const std::size_t demo_at = b.size();
  put_option_header(b, kTagDemo, 148);
  put_le(b, c.demo.control_state);
  put_le(b, c.demo.battery_percent);
  put_le(b, c.demo.theta_mdeg);
  put_le(b, c.demo.phi_mdeg);
  put_le(b, c.demo.psi_mdeg);
  put_le(b, c.demo.altitude_mm);
  put_le(b, c.demo.vx_mm_s);
  put_le(b, c.demo.vy_mm_s);
  put_le(b, c.demo.vz_mm_s);
  put_le(b, c.demo.num_frames);
  b.resize(demo_at + 148, 0);
  put_option_header(b, kTagTime, 8);
  const double whole = std::floor(std::max(0.0, c.drone_time_s));
  const auto sec = static_cast<std::uint32_t>(whole) & 0x7FFu;
  const auto usec = std::min<std::uint32_t>(999999u, static_cast<std::uint32_t>(std::lround((c.drone_time_s - whole) * 1e6)));
  put_le(b, static_cast<std::uint32_t>((sec << 21) | usec));
  const std::size_t raw_at = b.size();
  put_option_header(b, kTagRawMeasures, 52);
  b.resize(raw_at + 20, 0);
  put_le(b, c.battery_mv);
  b.resize(raw_at + 52, 0);
  const std::uint32_t sum = navdata_byte_sum(b, b.size());
  put_option_header(b, kTagChecksum, 8);
  put_le(b, sum);
  return b;
}

DemoRaw demo_from_nav_sample(const NavSample& n) {
  DemoRaw d;
  d.vx_mm_s = static_cast<float>(1e3 * n.vx_b);
  d.vy_mm_s = static_cast<float>(-1e3 * n.vy_b);
  d.altitude_mm = static_cast<std::int32_t>(std::lround(1e3 * n.z));
  d.phi_mdeg = static_cast<float>(n.roll / kMilliDegree);
  d.theta_mdeg = static_cast<float>(-n.pitch / kMilliDegree);
  d.psi_mdeg = static_cast<float>(-n.yaw / kMilliDegree);
  return d;
}

bool fix_navdata_checksum(std::span<std::uint8_t> b) {
  std::size_t at = 16;
  while (b.size() >= 16 && at + 4 <= b.size()) {
    const auto tag = read_le<std::uint16_t>(b, at);
    const auto size = read_le<std::uint16_t>(b, at + 2);
    if (size < 4 || at + size > b.size()) return false;
    if (tag == kTagChecksum) {
      if (size < 8) return false;
      const std::uint32_t sum = navdata_byte_sum(b, at);
      for (std::size_t i = 0; i < 4; ++i) b[at + 4 + i] = static_cast<std::uint8_t>(sum >> (8 * i));
      return true;
    }
    at += size;
  }
  return false;
}

bool SequenceTracker::accept(std::uint32_t seq) {
  ++s_.received;
  if (!last_) {
    last_ = seq;
    return true;
  }
  if (seq == *last_) {
    ++s_.duplicates;
    return false;
  }
  const bool ahead = seq > *last_;
  const std::uint32_t distance = ahead ? seq - *last_ : *last_ - seq;
  if (distance > kMaxJump) {
    // Off the run: the next of a candidate run, or the start of one.
    if (candidate_ && seq == *candidate_ + 1) ++candidate_run_;
    else candidate_run_ = 1;
    candidate_ = seq;
    if (candidate_run_ < kResyncPackets) {
      ++s_.off_run;
      return false;
    }
    ++s_.resyncs;
    last_ = seq;
    candidate_.reset();
    return true;
  }
  if (!ahead) {
    // A late packet: it was counted lost when its successor came.
    ++s_.late;
    if (s_.lost > 0) --s_.lost;
    return false;
  }
  s_.lost += seq - *last_ - 1;
  last_ = seq;
  return true;
}

std::optional<NavdataPacket> NavdataStream::accept(std::span<const std::uint8_t> datagram) {
  ++s_.datagrams;
  NavdataPacket p;
  try {
    p = decode_navdata(datagram);
  } catch (const InputError& e) {
    if (s_.rejected++ == 0) s_.first_rejection = e.what();
    return std::nullopt;
  }
  const bool fresh = seq_.accept(p.sequence);
  s_.sequence = seq_.stats();
  if (!fresh) return std::nullopt;
  if (!p.demo) {
    ++s_.without_demo;
    return std::nullopt;
  }
  return p;
}

std::string drone_state_name(std::uint32_t state_word, std::uint32_t control_state) {
  if (state_word & kStateEmergency) return "emergency";
  switch (control_state >> 16) {
    case 0:
    case 1: return "init";
    case 2: return "landed";
    case 3: return "flying";
    case 4: return "hovering";
    case 6: return "taking-off";
    case 8: return "landing";
    default: return "other";  // test, go-to-fix, looping
  }
}

double ClockOffset::update(double arrival_s, double drone_s) {
  const double sample = arrival_s - drone_s;
  // The bound the offset may have drifted up to since the least-delayed packet set it.
  const double allowed = offset_ + kDriftPpm * 1e-6 * (arrival_s - set_at_s_);
  if (!known_ || sample <= allowed) {
    offset_ = sample;
    set_at_s_ = arrival_s;
    known_ = true;
  }
  return offset_;
}

double DroneClock::unwrap(double option_time_s) {
  constexpr double kWrap = 2048.0;  // 11 bits of seconds
  if (last_ >= 0.0 && option_time_s < last_ - kWrap / 2) wraps_s_ += kWrap;
  last_ = option_time_s;
  return wraps_s_ + option_time_s;
}

std::string navdata_json(const NavdataPacket& p) {
  std::ostringstream o;
  o.precision(9);
  o << "{\"sequence\":" << p.sequence << ",\"state\":" << p.state << ",\"vision_flag\":" << p.vision_flag
    << ",\"flying\":" << (p.has(kStateFlying) ? "true" : "false") << ",\"demo_mode\":" << (p.has(kStateNavdataDemo) ? "true" : "false")
    << ",\"com_watchdog\":" << (p.has(kStateComWatchdog) ? "true" : "false")
    << ",\"emergency\":" << (p.has(kStateEmergency) ? "true" : "false")
    << ",\"low_battery\":" << (p.has(kStateLowBattery) ? "true" : "false") << ",\"options\":[";
  for (std::size_t i = 0; i < p.tags.size(); ++i) o << (i ? "," : "") << p.tags[i];
  o << "],\"checksum\":" << p.checksum;
  if (p.drone_time_s) o << ",\"drone_time_s\":" << *p.drone_time_s;
  if (p.battery_mv) o << ",\"battery_mv\":" << *p.battery_mv;
  if (p.demo) {
    const DemoRaw& d = *p.demo;
    const NavSample n = to_nav_sample(d, 0.0);
    o << ",\"demo\":{\"control_state\":" << d.control_state << ",\"major_state\":" << (d.control_state >> 16)
      << ",\"battery_percent\":" << d.battery_percent << ",\"theta_mdeg\":" << d.theta_mdeg << ",\"phi_mdeg\":" << d.phi_mdeg
      << ",\"psi_mdeg\":" << d.psi_mdeg << ",\"altitude_mm\":" << d.altitude_mm << ",\"vx_mm_s\":" << d.vx_mm_s
      << ",\"vy_mm_s\":" << d.vy_mm_s << ",\"vz_mm_s\":" << d.vz_mm_s << "},\"colibri\":{\"vx_b\":" << n.vx_b
      << ",\"vy_b\":" << n.vy_b << ",\"z\":" << n.z << ",\"roll\":" << n.roll << ",\"pitch\":" << n.pitch << ",\"yaw\":" << n.yaw
      << "}";
  }
  o << "}";
  return o.str();
}

}  // namespace colibri::ardrone
