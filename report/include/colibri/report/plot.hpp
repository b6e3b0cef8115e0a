// Plots through gnuplot (Debian's gnuplot-nox): every figure colibri draws is a gnuplot script run
// by this one function, so PNG and SVG come out the same everywhere.
#pragma once

#include <filesystem>

namespace colibri::report {

/// Runs gnuplot on `script`; throws std::runtime_error with gnuplot's first words when it fails.
void run_gnuplot(const std::filesystem::path& script);

}  // namespace colibri::report
