// Captures of a session with an AR.Drone made by other software (tcpdump, Wireshark; read with
// libpcap) turned into colibri flight logs: AT*PCMD on the command port becomes the u_* columns,
// navdata becomes the navdata columns (docs/real-drone.md).
#pragma once

#include <cstdint>
#include <string>

#include "colibri/ardrone/navdata.hpp"
#include "colibri/core/flight_log.hpp"

namespace colibri::capture {

struct CaptureOptions {
  int navdata_port = 5554;  ///< UDP, from the drone
  int at_port = 5556;       ///< UDP, to the drone
  void validate() const;    ///< throws InputError naming a port outside [1, 65535]
};

struct CaptureStats {
  std::uint64_t frames = 0;             ///< link-layer frames read
  std::uint64_t other = 0;              ///< not UDP on those ports (video, ARP, fragments, ...), skipped
  std::uint64_t navdata_packets = 0;    ///< datagrams from the navdata port
  std::uint64_t navdata_rejected = 0;   ///< of those, malformed or with a bad checksum
  std::uint64_t navdata_without_demo = 0;
  std::uint64_t navdata_without_time = 0;  ///< accepted, but no time option (demo mode)
  bool drone_clock = false;  ///< rows are on the drone's clock (every sample had its time option)
  ardrone::SequenceStats sequence;               ///< of the accepted navdata
  std::uint64_t at_datagrams = 0, pcmd = 0, at_errors = 0;
  std::string first_rejection;          ///< the first rejected navdata's message, for the user
};

struct ImportedCapture {
  /// t on the drone's clock from the first navdata sample (the capture's when a sample lacks the
  /// time option); the link group: sequence number, capture time on the same clock, drone state;
  /// u_* empty throughout when no AT*PCMD was seen.
  FlightLog log;
  CaptureStats stats;
};

/// Reads a capture file. Throws InputError naming the file when libpcap cannot read it, its link
/// type is not Ethernet, Linux cooked, raw IP or BSD loopback, or it holds no navdata sample.
ImportedCapture import_capture(const std::string& path, const CaptureOptions& o = {});

}  // namespace colibri::capture
