// Capture import with libpcap (capture.hpp). libpcap hands over link-layer frames; the few bytes
// of Ethernet/IPv4/UDP framing down to the datagram are read here.
#include "colibri/capture/capture.hpp"

#include <pcap/pcap.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/core/error.hpp"

namespace colibri::capture {

namespace {

struct Datagram {
  int src_port = 0, dst_port = 0;
  std::span<const std::uint8_t> payload;
};

std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

// The UDP datagram in a link-layer frame, if it is one (IPv4, unfragmented).
std::optional<Datagram> udp_in(int link, std::span<const std::uint8_t> f) {
  std::size_t at = 0;
  switch (link) {
    case DLT_EN10MB: {
      if (f.size() < 14) return std::nullopt;
      std::uint16_t type = be16(f.data() + 12);
      at = 14;
      while (type == 0x8100 || type == 0x88A8) {  // VLAN tags
        if (f.size() < at + 4) return std::nullopt;
        type = be16(f.data() + at + 2);
        at += 4;
      }
      if (type != 0x0800) return std::nullopt;
      break;
    }
    case DLT_LINUX_SLL:
      if (f.size() < 16 || be16(f.data() + 14) != 0x0800) return std::nullopt;
      at = 16;
      break;
    case DLT_NULL:
      if (f.size() < 4 || (f[0] != 2 && f[3] != 2)) return std::nullopt;  // AF_INET, either byte order
      at = 4;
      break;
    case DLT_RAW:
    case DLT_IPV4:
      break;
    default:
      return std::nullopt;
  }
  if (f.size() < at + 20 || (f[at] >> 4) != 4) return std::nullopt;
  const std::size_t ihl = static_cast<std::size_t>(f[at] & 0x0F) * 4;
  const std::size_t total = be16(f.data() + at + 2);
  const bool fragment = (be16(f.data() + at + 6) & 0x3FFF) != 0;  // more fragments, or an offset
  if (ihl < 20 || f[at + 9] != 17 || fragment || total < ihl + 8 || f.size() < at + total) return std::nullopt;
  const std::uint8_t* u = f.data() + at + ihl;
  const std::size_t len = be16(u + 4);
  if (len < 8 || ihl + len > total) return std::nullopt;
  return Datagram{be16(u), be16(u + 2), f.subspan(at + ihl + 8, len - 8)};
}

}  // namespace

namespace {

// A navdata sample as captured, before the clocks are matched.
struct Captured {
  double arrival;            // s, capture clock
  std::optional<double> drone;  // s, the drone's clock unwrapped (time option)
  std::uint32_t seq;
  std::string state;
  NavSample nav;
};
// An AT*PCMD as captured: what the drone flies from when it receives it.
struct Sent {
  double capture;  // s, capture clock
  Vec4 u;
};

// The capture's clock minus the drone's, as a function of the drone's: per second of drone time
// the least-delayed packet (the smallest arrival - drone time), joined by straight lines. A
// constant offset when both clocks keep time; it follows a capture clock that is slewed or drifts
// (a laptop's NTP), and a jump in it becomes a ramp whose stretched steps identification cuts.
// A second whose every packet came late (a Wi-Fi burst) is a local bump, and is left out.
class ClockMap {
 public:
  explicit ClockMap(const std::vector<Captured>& nav) {
    for (const Captured& c : nav) {
      const double off = c.arrival - *c.drone;
      if (pts_.empty() || std::floor(pts_.back().first) != std::floor(*c.drone)) {
        pts_.push_back({*c.drone, off});
      } else if (off < pts_.back().second) {
        pts_.back() = {*c.drone, off};
      }
    }
    std::vector<std::pair<double, double>> kept;
    for (std::size_t k = 0; k < pts_.size(); ++k) {
      const bool bump = k > 0 && k + 1 < pts_.size() && pts_[k].second > pts_[k - 1].second + kBump_s &&
                        pts_[k].second > pts_[k + 1].second + kBump_s;
      if (!bump) kept.push_back(pts_[k]);
    }
    pts_ = std::move(kept);
  }
  /// s to add to a drone time to put it on the capture's clock.
  /// s to add to a drone time to put it on the capture's clock; before the first second's point
  /// and after the last one, the line through the two nearest.
  double offset(double drone_s) const {
    if (pts_.size() == 1) return pts_.front().second;
    auto it = std::upper_bound(pts_.begin() + 1, pts_.end() - 1, drone_s, [](double d, const auto& p) { return d < p.first; });
    const auto& [d1, o1] = *it;
    const auto& [d0, o0] = *(it - 1);
    return o0 + (o1 - o0) * (drone_s - d0) / (d1 - d0);
  }

 private:
  static constexpr double kBump_s = 0.002;  // above both neighbours by more: a late second, not the clocks
  std::vector<std::pair<double, double>> pts_;  // (drone time, offset) of each second's least-delayed packet
};

// Rows on the drone's clock mapped onto the capture's (ClockMap), from the first sample; the
// command of each row is the last one captured at or before it on that clock (a command acts
// when the drone receives it).
void to_rows(const std::vector<Captured>& nav, const std::vector<Sent>& sent, bool drone_clock, FlightLog& log) {
  std::optional<ClockMap> map;
  if (drone_clock) map.emplace(nav);
  auto t_of = [&](const Captured& c) { return map ? *c.drone + map->offset(*c.drone) : c.arrival; };
  const double t0 = t_of(nav.front());
  // Microseconds, the resolution of both clocks: no float noise in the written times.
  auto us = [](double s) { return std::round(s * 1e6) / 1e6; };
  std::size_t k = 0;
  Vec4 u = Vec4::Zero();
  for (const Captured& c : nav) {
    LogRow row;
    row.t = us(t_of(c) - t0);
    if (!log.rows.empty() && !(row.t > log.rows.back().t)) continue;  // same time stamp
    while (k < sent.size() && us(sent[k].capture - t0) <= row.t) u = sent[k++].u;
    row.nav = c.nav;
    row.nav.t = row.t;
    row.u = u;
    row.has_link = true;
    row.seq = c.seq;
    row.t_rx = us(c.arrival - t0);
    row.state = c.state;
    log.rows.push_back(std::move(row));
  }
}

}  // namespace

void CaptureOptions::validate() const {
  for (const auto& [name, port] : {std::pair{"--navdata-port", navdata_port}, std::pair{"--at-port", at_port}})
    if (port < 1 || port > 65535) throw InputError(std::string("import: ") + name + " must be in [1, 65535], got " + std::to_string(port));
}

ImportedCapture import_capture(const std::string& path, const CaptureOptions& o) {
  o.validate();
  char err[PCAP_ERRBUF_SIZE] = {};
  std::unique_ptr<pcap_t, void (*)(pcap_t*)> pc(pcap_open_offline(path.c_str(), err), pcap_close);
  if (!pc) throw InputError(path + ": cannot read the capture: " + err);
  const int link = pcap_datalink(pc.get());
  if (link != DLT_EN10MB && link != DLT_LINUX_SLL && link != DLT_NULL && link != DLT_RAW && link != DLT_IPV4)
    throw InputError(path + ": link type " + std::to_string(link) + " (" + (pcap_datalink_val_to_name(link) ? pcap_datalink_val_to_name(link) : "?") +
                     ") is not Ethernet, Linux cooked, raw IP or loopback");
  ImportedCapture out;
  out.log.source = path;
  out.log.groups.link = true;
  CaptureStats& st = out.stats;
  ardrone::NavdataStream navdata;
  ardrone::DroneClock clock;
  ardrone::AtSequence sequence;  // what the drone ignored, the import ignores
  std::vector<Captured> nav;
  std::vector<Sent> sent;
  pcap_pkthdr* h = nullptr;
  const std::uint8_t* data = nullptr;
  int r = 0;
  while ((r = pcap_next_ex(pc.get(), &h, &data)) == 1) {
    ++st.frames;
    const double t = static_cast<double>(h->ts.tv_sec) + 1e-6 * static_cast<double>(h->ts.tv_usec);
    const auto d = udp_in(link, std::span<const std::uint8_t>(data, h->caplen));
    if (!d) {
      ++st.other;
      continue;
    }
    if (d->dst_port == o.at_port) {
      ++st.at_datagrams;
      const ardrone::AtParse p = ardrone::parse_at(std::string_view(reinterpret_cast<const char*>(d->payload.data()), d->payload.size()));
      st.at_errors += p.errors.size();
      for (const ardrone::AtCommand& c : p.commands) {
        if (!sequence.accept(c.sequence)) continue;
        if (c.name != "PCMD" && c.name != "PCMD_MAG") continue;
        try {
          const ardrone::PcmdCommand pc_cmd = read_pcmd(c);
          sent.push_back({t, pc_cmd.hover ? Vec4::Zero() : ardrone::command_from_pcmd(pc_cmd.p)});
          ++st.pcmd;
        } catch (const InputError&) {
          ++st.at_errors;
        }
      }
    } else if (d->src_port == o.navdata_port) {
      const std::optional<ardrone::NavdataPacket> p = navdata.accept(d->payload);
      if (!p) continue;
      std::optional<double> drone;
      if (p->drone_time_s) drone = clock.unwrap(*p->drone_time_s);
      else ++st.navdata_without_time;
      nav.push_back({t, drone, p->sequence, ardrone::drone_state_name(p->state, p->demo->control_state), ardrone::to_nav_sample(*p->demo, 0.0)});
    } else {
      ++st.other;
    }
  }
  if (r == -1) throw InputError(path + ": capture read error after frame " + std::to_string(st.frames) + ": " + pcap_geterr(pc.get()));
  const ardrone::NavdataStreamStats& ns = navdata.stats();
  st.navdata_packets = ns.datagrams;
  st.navdata_rejected = ns.rejected;
  st.navdata_without_demo = ns.without_demo;
  st.sequence = ns.sequence;
  st.first_rejection = ns.first_rejection;
  if (nav.empty())
    throw InputError(path + ": no navdata sample (UDP from port " + std::to_string(o.navdata_port) + " with a demo option) in " +
                     std::to_string(st.frames) + " frames" + (st.first_rejection.empty() ? "" : "; first rejected: " + st.first_rejection));
  // The drone's clock only when every sample has it: two clocks in one log would step.
  st.drone_clock = st.navdata_without_time == 0;
  to_rows(nav, sent, st.drone_clock, out.log);
  if (sent.empty())
    for (LogRow& row : out.log.rows) row.has_u = false;
  return out;
}

}  // namespace colibri::capture
