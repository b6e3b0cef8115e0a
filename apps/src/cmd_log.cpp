// `colibri log`: flight logs: check, trim and add-truth.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/log_trim.hpp"
#include "colibri/importers/table.hpp"

namespace colibri::apps {
namespace {

struct LogCommands {
  std::string cmdline;
  CLI::App* log = nullptr;
  std::vector<std::string> log_files;
  CLI::App* lcheck = nullptr;
  std::string join_log, join_truth, join_out;
  double join_align_s = 0.0;
  CLI::App* ljoin = nullptr;
  std::string trim_log_file, trim_out;
  LogTrim trim;
  CLI::App* ltrim = nullptr;
  void add(CLI::App& app);
};

void LogCommands::add(CLI::App& app) {
  log = app.add_subcommand("log", "Flight logs (docs/formats.md)");
  log->require_subcommand(1);
  lcheck = log->add_subcommand("check", "Validate flight logs and print a summary of each");
  lcheck->add_option("FILE", log_files, "flight log(s)")->required();
  lcheck->callback([&] {
    for (const auto& f : log_files) {
      LogReader r(f);
      LogRow row;
      std::size_t n = 0;
      double t0 = 0, t1 = 0, max_gap = 0, prev = 0;
      std::size_t fixes = 0, events = 0;
      while (r.next(row)) {
        if (!row.has_nav) {
          ++events;
          continue;
        }
        if (n == 0) t0 = row.t;
        else max_gap = std::max(max_gap, row.t - prev);
        prev = t1 = row.t;
        fixes += row.has_vis ? 1 : 0;
        ++n;
      }
      const auto& g = r.groups();
      std::string groups;
      for (const auto& [on, name] : {std::pair{g.vis, "vis"}, {g.est, "est"}, {g.ref, "ref"}, {g.gt, "gt"}, {g.link, "link"}, {g.event, "event"}})
        if (on) groups += std::string(groups.empty() ? "" : " ") + name;
      std::cout << f << ": " << n << " rows, " << fmt(t1 - t0, 3) << " s, "
                << fmt(n > 1 ? static_cast<double>(n - 1) / (t1 - t0) : 0.0, 1) << " Hz mean, largest gap "
                << fmt(max_gap, 3) << " s, " << fixes << " visual fixes, " << events << " event rows; optional groups: "
                << (groups.empty() ? "none" : groups) << "\n";
    }
  });

  ltrim = log->add_subcommand("trim", "Keep a stretch of a log: a time window, or the excitation without take-off and landing");
  ltrim->add_option("FILE", trim_log_file, "flight log")->required();
  ltrim->add_option("--out", trim_out, "flight log to write (atomically)")->required();
  ltrim->add_option("--from", trim.from_s, "keep rows from this log time on, s");
  ltrim->add_option("--to", trim.to_s, "keep rows up to this log time, s");
  ltrim->add_flag("--excitation-only", trim.excitation_only,
                  "from the first to the last non-zero command while the drone is airborne (the state column's flying or hovering)");
  ltrim->callback([&] {
    const FlightLog in = read_log(trim_log_file);
    const FlightLog out = trim_log(in, trim);
    ensure_parent_dir(trim_out);
    write_log(trim_out, out);
    std::cout << "wrote " << trim_out << ": " << out.rows.size() << " of " << in.rows.size() << " rows, " << fmt(out.rows.front().t, 3)
              << "-" << fmt(out.rows.back().t, 3) << " s\n";
  });

  ljoin = log->add_subcommand("add-truth",
                               "Add ground truth (the emulator's, emulate --truth, or any log with gt_*) to a log of the same flight");
  ljoin->add_option("FILE", join_log, "flight log `colibri fly` wrote")->required();
  ljoin->add_option("--truth", join_truth, "a log of that flight with gt_* (the emulator's own)")->required();
  ljoin->add_option("--out", join_out, "flight log to write (atomically), with the gt columns")->required();
  ljoin->add_option("--align", join_align_s,
                    "the truth is on another clock: find the offset within +-S s by correlating z with gt_z, and "
                    "interpolate the truth at each row");
  ljoin->callback([&] {
    if (ljoin->count("--align")) {
      if (!(join_align_s > 0.0 && join_align_s <= 600.0)) throw InputError("add-truth: --align must be in (0, 600] s");
      const FlightLog flight = read_log(join_log);
      const importers::Mapped truth = importers::truth_of(read_log(join_truth));
      const importers::Alignment a = importers::align_altitude(flight, truth, join_align_s, 0.9);
      const FlightLog joined = importers::add_truth(flight, truth, a.offset_s);
      std::size_t with = 0;
      for (const LogRow& r : joined.rows) with += r.has_gt ? 1 : 0;
      ensure_parent_dir(join_out);
      write_log(join_out, joined);
      std::cout << "wrote " << join_out << ": " << with << " of " << joined.rows.size() << " rows with ground truth; "
                << truth_clock_text(a.offset_s) << " (altitude correlation " << fmt(a.correlation, 3) << ")\n";
      return;
    }
    // 0.5 ms: navdata carries its time to the microsecond, and packets are 5 ms apart.
    const FlightLog joined = with_truth(read_log(join_log), read_log(join_truth), 5e-4);
    ensure_parent_dir(join_out);
    write_log(join_out, joined);
    std::cout << "wrote " << join_out << ": " << joined.rows.size() << " rows with ground truth\n";
  });
}

}  // namespace

std::shared_ptr<void> add_log_commands(CLI::App& app, const std::string& cmdline) { return make_group<LogCommands>(app, cmdline); }

}  // namespace colibri::apps
