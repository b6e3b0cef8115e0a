// `colibri import`: another client's session, from a capture, as a flight log.
#include "commands.hpp"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/capture/capture.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/log_trim.hpp"
#include "colibri/importers/table.hpp"
#include "colibri/rosbags/bag.hpp"

namespace colibri::apps {
namespace {

struct ImportCommands {
  std::string cmdline;
  std::string capture_file, capture_out;
  std::string map_file, truth_file, truth_map_file;
  double align_max_s = 0.0;
  capture::CaptureOptions capture_opt;
  rosbags::BagOptions bag_opt;
  int port_base = 0;
  LogTrim trim;
  CLI::App* import = nullptr;
  void add(CLI::App& app);
  void import_table();
  void import_bag();
  void write_and_say(FlightLog log, const std::vector<std::string>& notes);
};

void ImportCommands::import_bag() {
  rosbags::BagImport b = rosbags::import_bag(capture_file, bag_opt);
  write_and_say(std::move(b.log), b.notes);
}

void ImportCommands::import_table() {
  if (!truth_file.empty() && truth_map_file.empty()) throw InputError("import: --truth needs --truth-map");
  if (import->count("--align") && !(align_max_s > 0.0 && align_max_s <= 600.0))
    throw InputError("import: --align must be in (0, 600] s");
  const importers::TableMap log_map = importers::read_map(map_file, importers::TableMap::Role::kLog);
  const importers::Mapped m = importers::apply_map(importers::read_source(capture_file, log_map), log_map);
  FlightLog log = importers::to_log(m);
  std::vector<std::string> notes = m.notes;
  if (!truth_file.empty()) {
    if (log.groups.gt) throw InputError("import: " + map_file + " maps gt_* already; leave out --truth");
    const importers::TableMap truth_map = importers::read_map(truth_map_file, importers::TableMap::Role::kTruth);
    const importers::Mapped truth = importers::apply_map(importers::read_source(truth_file, truth_map), truth_map);
    double offset = 0.0;
    if (import->count("--align")) {
      const importers::Alignment a = importers::align_altitude(log, truth, align_max_s, 0.9);
      offset = a.offset_s;
      notes.push_back(truth_clock_text(offset) + " (altitude correlation " + fmt(a.correlation, 3) + ")");
    }
    for (const std::string& n : truth.notes) notes.push_back(n);
    log = importers::add_truth(log, truth, offset);
    std::size_t with = 0;
    for (const LogRow& r : log.rows) with += r.has_gt ? 1 : 0;
    notes.push_back(std::to_string(with) + " of " + std::to_string(log.rows.size()) + " rows within the truth's span");
  }
  write_and_say(std::move(log), notes);
}

// Trims, writes, and says in one line what was read: rows, span, rate, gaps; then the notes.
void ImportCommands::write_and_say(FlightLog log, const std::vector<std::string>& notes) {
  const std::size_t read = log.rows.size();
  if (trim.from_s || trim.to_s || trim.excitation_only) log = trim_log(log, trim);
  if (log.rows.empty()) throw InputError("import: " + capture_file + ": no rows left after --from/--to");
  // The gaps: steps over 1.5 median steps.
  std::vector<double> steps;
  for (std::size_t i = 1; i < log.rows.size(); ++i) steps.push_back(log.rows[i].t - log.rows[i - 1].t);
  std::vector<double> sorted = steps;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  std::size_t gaps = 0;
  double widest = 0.0;
  for (double s : steps)
    if (s > 1.5 * median) ++gaps, widest = std::max(widest, s);
  ensure_parent_dir(capture_out);
  write_log(capture_out, log);
  const double span = log.rows.back().t - log.rows.front().t;
  std::cout << read << " rows of " << capture_file;
  if (log.rows.size() != read) std::cout << ", " << log.rows.size() << " kept";
  std::cout << ", " << fmt(log.rows.front().t, 3) << "-" << fmt(log.rows.back().t, 3) << " s at "
            << fmt(median > 0.0 ? 1.0 / median : 0.0, 1) << " Hz (median step " << fmt(median * 1e3, 1) << " ms), " << gaps
            << (gaps == 1 ? " gap" : " gaps") << " over 1.5 steps" << (gaps ? " (widest " + fmt(widest * 1e3, 1) + " ms)" : std::string()) << "; "
            << (log.rows.front().has_u ? "commands" : "no commands") << (log.groups.gt ? ", ground truth" : "") << "; wrote "
            << capture_out << " (" << fmt(span, 2) << " s)\n";
  for (const std::string& n : notes) std::cout << "  " << n << "\n";
}

void ImportCommands::add(CLI::App& app) {
  import = app.add_subcommand("import",
                              "Turn a capture (tcpdump, Wireshark) of a session with an AR.Drone, a ROS bag of ardrone_autonomy, "
                              "or another tool's CSV or MATLAB file under a column map, into a flight log");
  import->add_option("FILE", capture_file, "pcap file, ROS bag (.bag, ardrone_autonomy), or a CSV table or MATLAB .mat file with --map")
      ->required();
  auto* map = import->add_option("--map", map_file, "column map (colibri-map/1, docs/formats.md): FILE is a CSV table or a .mat");
  auto* truth = import->add_option("--truth", truth_file, "motion capture's CSV table or .mat, for the gt columns")->needs(map);
  import->add_option("--truth-map", truth_map_file, "column map of the --truth table (its gt_* columns)")->needs(truth);
  import->add_option("--align", align_max_s,
                     "the truth's clock is another one: find its offset within +-S s by correlating the log's z with gt_z")
      ->needs(truth);
  import->add_option("--out", capture_out, "flight log to write (atomically)")->required();
  auto* base = import->add_option("--port-base", port_base, "navdata port, as fly's; AT commands on +2 (default 5554)");
  import->add_option("--navdata-port", capture_opt.navdata_port, "UDP port the drone sends navdata from")->capture_default_str()->excludes(base);
  import->add_option("--at-port", capture_opt.at_port, "UDP port the drone takes AT commands on")->capture_default_str()->excludes(base);
  import->add_option("--from", trim.from_s, "keep rows from this log time on, s");
  import->add_option("--to", trim.to_s, "keep rows up to this log time, s");
  import->add_option("--navdata-topic", bag_opt.navdata_topic, "ROS bag: the ardrone_autonomy/Navdata topic")
      ->capture_default_str()->excludes(map);
  import->add_option("--cmd-topic", bag_opt.cmd_topic, "ROS bag: the geometry_msgs/Twist command topic")
      ->capture_default_str()->excludes(map);
  import->add_flag("--excitation-only", trim.excitation_only,
                   "keep the rows from the first to the last non-zero command while the drone flies (no take-off, no landing)");
  import->callback([&] {
    if (!map_file.empty()) return import_table();
    if (rosbags::is_bag_file(capture_file)) return import_bag();
    if (import->count("--navdata-topic") || import->count("--cmd-topic"))
      throw InputError("import: --navdata-topic and --cmd-topic are for a ROS bag (FILE.bag)");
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
