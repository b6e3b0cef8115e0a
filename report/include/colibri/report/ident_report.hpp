// The identification report: a table of the figures and plots like the paper's Fig. 2 (measured
// against simulated response and residuals per axis), drawn by gnuplot (PNG and SVG).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "colibri/ident/identify.hpp"

namespace colibri::report {

using ident::Figures;
using ident::IdentResult;
using ident::Segment;
using ident::Simulated;


/// The figures as a plain-text table (one row per channel), for the terminal.
std::string ident_table(const IdentResult& r, const std::optional<Figures>& validation);

/// Writes DIR/report.md and DIR/fig2_<axis>.png/.svg, the plots of the longest of `segments`
/// (held_out: they are validation flights, else training flights). Throws std::runtime_error when
/// gnuplot cannot be run.
void write_ident_report(const std::filesystem::path& dir, const IdentResult& r, const std::optional<Figures>& validation,
                        const std::vector<Segment>& segments, bool held_out, const std::string& command);

}  // namespace colibri::report
