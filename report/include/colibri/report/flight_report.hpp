// `colibri report`: a flown mission's figures as the paper shows them: per-axis RMSE and maximum
// error (Tables I and II), each axis against its reference and the top view (Figs. 8-11), and
// odometry against filter against vision against truth (Figs. 3 and 12).
#pragma once

#include <filesystem>
#include <string>

#include "colibri/core/flight_log.hpp"
#include "colibri/report/flight_figures.hpp"

namespace colibri::report {

/// The figures as a text table (stdout).
std::string flight_table(const FlightFigures& f);

/// Writes report.md, axes.{png,svg}, topview.{png,svg} and estimation.{png,svg} into dir.
void write_flight_report(const std::filesystem::path& dir, const FlightLog& log, const FlightFigures& f, double skip_s,
                         const std::string& command);

}  // namespace colibri::report
