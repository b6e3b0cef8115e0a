// `colibri import`: another client's session, from a capture, as a flight log.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/capture/capture.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/log_trim.hpp"

namespace colibri::apps {
namespace {

struct ImportCommands {
  std::string cmdline;
  std::string capture_file, capture_out;
  capture::CaptureOptions capture_opt;
  int port_base = 0;
  LogTrim trim;
  CLI::App* import = nullptr;
  void add(CLI::App& app);
};

void ImportCommands::add(CLI::App& app) {
  import = app.add_subcommand("import", "Turn a capture (tcpdump, Wireshark) of a session with an AR.Drone into a flight log");
  import->add_option("CAPTURE", capture_file, "pcap file")->required();
  import->add_option("--out", capture_out, "flight log to write (atomically)")->required();
  auto* base = import->add_option("--port-base", port_base, "navdata port, as fly's; AT commands on +2 (default 5554)");
  import->add_option("--navdata-port", capture_opt.navdata_port, "UDP port the drone sends navdata from")->capture_default_str()->excludes(base);
  import->add_option("--at-port", capture_opt.at_port, "UDP port the drone takes AT commands on")->capture_default_str()->excludes(base);
  import->add_option("--from", trim.from_s, "keep rows from this log time on, s");
  import->add_option("--to", trim.to_s, "keep rows up to this log time, s");
  import->add_flag("--excitation-only", trim.excitation_only,
                   "keep the rows from the first to the last non-zero command while the drone flies (no take-off, no landing)");
  import->callback([&] {
    if (import->count("--port-base")) {
      if (port_base < 1 || port_base > 65533) throw InputError("import: --port-base must be in [1, 65533]");
      capture_opt.navdata_port = port_base;
      capture_opt.at_port = port_base + 2;
    }
    capture::ImportedCapture c = capture::import_capture(capture_file, capture_opt);
    const std::size_t captured = c.log.rows.size();
    if (trim.from_s || trim.to_s || trim.excitation_only) c.log = trim_log(c.log, trim);
    ensure_parent_dir(capture_out);
    write_log(capture_out, c.log);
    const capture::CaptureStats& s = c.stats;
    if (!s.drone_clock)
      std::cerr << "import: warning: " << s.navdata_without_time << " navdata samples without the time option (demo mode): t is the "
                   "capture's arrival time, with its jitter, and ident refuses such a log unless --force\n";
    std::cout << captured << " navdata samples over " << fmt(c.log.rows.back().t, 2) << " s on the "
              << (s.drone_clock ? "drone's" : "capture's") << " clock";
    if (c.log.rows.size() != captured)
      std::cout << ", " << c.log.rows.size() << " kept (" << fmt(c.log.rows.front().t, 2) << "-" << fmt(c.log.rows.back().t, 2) << " s)";
    std::cout << " from " << s.frames
              << " frames; navdata lost " << s.sequence.lost << ", late " << s.sequence.late << ", duplicated "
              << s.sequence.duplicates << ", rejected " << s.navdata_rejected << "; " << s.pcmd << " AT*PCMD in "
              << s.at_datagrams << " datagrams (" << s.at_errors << " malformed)"
              << (s.pcmd ? "" : "; no commands: u_* left empty, ident will refuse this log") << "; wrote " << capture_out << "\n";
    if (!s.first_rejection.empty()) std::cerr << "first rejected navdata: " << s.first_rejection << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_import_commands(CLI::App& app, const std::string& cmdline) { return make_group<ImportCommands>(app, cmdline); }

}  // namespace colibri::apps
