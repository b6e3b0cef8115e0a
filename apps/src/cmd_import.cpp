// `colibri import`: another client's session, from a capture, as a flight log.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/capture/capture.hpp"
#include "colibri/core/error.hpp"

namespace colibri::apps {
namespace {

struct ImportCommands {
  std::string cmdline;
  std::string capture_file, capture_out;
  capture::CaptureOptions capture_opt;
  CLI::App* import = nullptr;
  void add(CLI::App& app);
};

void ImportCommands::add(CLI::App& app) {
  import = app.add_subcommand("import", "Turn a capture (tcpdump, Wireshark) of a session with an AR.Drone into a flight log");
  import->add_option("CAPTURE", capture_file, "pcap file")->required();
  import->add_option("--out", capture_out, "flight log to write (atomically)")->required();
  import->add_option("--navdata-port", capture_opt.navdata_port, "UDP port the drone sends navdata from")->capture_default_str();
  import->add_option("--at-port", capture_opt.at_port, "UDP port the drone takes AT commands on")->capture_default_str();
  import->callback([&] {
    const capture::ImportedCapture c = capture::import_capture(capture_file, capture_opt);
    ensure_parent_dir(capture_out);
    write_log(capture_out, c.log);
    const capture::CaptureStats& s = c.stats;
    std::cout << c.log.rows.size() << " navdata samples over " << fmt(c.log.rows.back().t, 2) << " s from " << s.frames
              << " frames; navdata lost " << s.sequence.lost << ", reordered " << s.sequence.reordered << ", duplicated "
              << s.sequence.duplicates << ", rejected " << s.navdata_rejected << "; " << s.pcmd << " AT*PCMD in "
              << s.at_datagrams << " datagrams (" << s.at_errors << " malformed)"
              << (s.pcmd ? "" : "; no commands: u_* left empty, ident will refuse this log") << "; wrote " << capture_out << "\n";
    if (!s.first_rejection.empty()) std::cerr << "first rejected navdata: " << s.first_rejection << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_import_commands(CLI::App& app, const std::string& cmdline) { return make_group<ImportCommands>(app, cmdline); }

}  // namespace colibri::apps
