// `colibri demo`'s report: the Fig. 2 check, Tables I and II against the paper's, the experiments'
// figures and the parameter files, joined in one markdown page.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "colibri/report/flight_figures.hpp"

namespace colibri::report {

/// Writes dir/report.md from the figures of the demo's flights (keys: hover, waypoints, circle,
/// eight, circle_untuned, eight_untuned) and dir/tuned.yaml; returns Tables I and II as text.
std::string write_demo_report(const std::filesystem::path& dir, const std::map<std::string, FlightFigures>& figs, bool in_process,
                              const std::string& cmdline);

}  // namespace colibri::report
