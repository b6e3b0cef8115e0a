// A long flight's watch (gauges.hpp).
#include "colibri/flight/gauges.hpp"

#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::flight {

ProcessGauges read_process_gauges() {
  ProcessGauges g;
  std::ifstream status("/proc/self/status");
  for (std::string key; status >> key;) {
    if (key == "VmRSS:") {
      status >> g.rss_kb;
      break;
    }
    status.ignore(1 << 12, '\n');
  }
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++g.fds;
  if (g.fds > 0) --g.fds;  // the directory's own, open while it is read
  return g;
}

GaugeLog::GaugeLog(const std::filesystem::path& path) : path_(path), partial_(path.string() + ".partial") {
  out_.open(partial_, std::ios::trunc);
  if (!out_) throw InputError(partial_.string() + ": cannot write the gauges");
  out_ << kHeader << '\n' << std::flush;
}

void GaugeLog::write(const LoopGauges& g, const LinkQueues& q, std::size_t log_buffer_bytes) {
  const ProcessGauges p = read_process_gauges();
  out_ << format_fixed(g.t, 3) << ',' << format_fixed(g.mission_s, 3) << ',' << p.rss_kb << ',' << p.fds << ',' << q.navdata_peak << ','
       << q.navdata_bound << ',' << q.navdata_overflow << ',' << q.images_peak << ',' << q.images_bound << ','
       << g.estimator.filter_history << ',' << g.estimator.commands << ',' << g.estimator.attitudes << ',' << log_buffer_bytes << ','
       << q.latency_cycles << '\n'
       << std::flush;
}

void GaugeLog::close() {
  out_.close();
  if (!out_) throw InputError(partial_.string() + ": write error");
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw InputError(path_.string() + ": cannot move the gauges into place: " + ec.message());
}

}  // namespace colibri::flight
