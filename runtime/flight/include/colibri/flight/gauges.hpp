// A long flight's watch (`colibri fly --gauges`): every reading of the loop's gauges, with the
// link's queues, the log writer's buffer and the process's resident memory and open descriptors,
// as one CSV row (docs/performance.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "colibri/flight/ardrone_link.hpp"
#include "colibri/flight/runtime.hpp"

namespace colibri::flight {

/// This process, from /proc/self.
struct ProcessGauges {
  std::uint64_t rss_kb = 0;  ///< resident memory, kB (VmRSS)
  std::uint64_t fds = 0;     ///< open file descriptors
};
ProcessGauges read_process_gauges();

/// Rows to `<path>.partial` as they come, flushed; close() renames it to `path`, so a killed flight
/// leaves the partial file and an existing `path` untouched until the end.
class GaugeLog {
 public:
  explicit GaugeLog(const std::filesystem::path& path);  ///< throws InputError when it cannot write
  void write(const LoopGauges& g, const LinkQueues& q, std::size_t log_buffer_bytes);
  void close();  ///< throws InputError on a write error
  static constexpr const char* kHeader =
      "t_s,mission_s,rss_kb,fds,navdata_queue_peak,navdata_queue_bound,navdata_overflow,image_queue_peak,"
      "image_queue_bound,filter_history_peak,commands_peak,attitudes_peak,log_buffer_bytes,latency_cycles";

 private:
  std::filesystem::path path_, partial_;
  std::ofstream out_;
};

}  // namespace colibri::flight
