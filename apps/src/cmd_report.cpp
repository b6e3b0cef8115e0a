// `colibri report`: a flown mission's tables and figures.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/report/flight_figures.hpp"
#include "colibri/report/flight_report.hpp"

namespace colibri::apps {
namespace {

struct ReportCommands {
  std::string cmdline;
  std::string report_log, report_out;
  double report_skip = 5.0;
  CLI::App* report = nullptr;
  void add(CLI::App& app);
};

void ReportCommands::add(CLI::App& app) {
  report = app.add_subcommand("report", "Tables and figures of a flown mission (docs/runtime.md)");
  report->add_option("LOG", report_log, "flight log the runtime wrote")->required();
  report->add_option("--out", report_out, "directory for report.md and the figures")->required();
  report->add_option("--skip", report_skip, "settling time left out of the errors, s")->capture_default_str();
  report->callback([&] {
    if (!(report_skip >= 0)) throw InputError("--skip must be >= 0 s");
    const FlightLog fl = read_log(report_log);
    const auto figs = report::analyse(fl, report_skip);
    report::write_flight_report(report_out, fl, figs, report_skip, cmdline);
    std::cout << report::flight_table(figs) << "wrote " << (std::filesystem::path(report_out) / "report.md").string() << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_report_commands(CLI::App& app, const std::string& cmdline) { return make_group<ReportCommands>(app, cmdline); }

}  // namespace colibri::apps
