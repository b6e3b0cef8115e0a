// The simulator held against real flights, statistic by statistic (docs/simulator.md, "Calibration").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"

namespace colibri::calibration {

struct CalibrationOptions {
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5};
  std::string plant = "ardrone";
  double hover_s = 60.0;  ///< s of steady hover the simulator flies per seed
};

/// One statistic: its value on each real flight and on each simulated one, and the band the median
/// of the simulated ones must lie in: the real values' range widened by 25 % at each end. (The
/// median, because a random statistic of one seed, a dead reckoning, may lie anywhere.)
struct Statistic {
  std::string name;
  std::string unit;
  double scale = 1.0;          ///< to the unit, for the table
  std::vector<double> real;       ///< per real flight, NaN where a flight cannot give it
  std::vector<double> simulated;
  bool checked = true;         ///< false: reported, not held to the band
  std::vector<double> real_values() const;  ///< real without the NaNs
  double lo() const;
  double hi() const;
  double simulated_median() const;
  bool inside() const;         ///< the simulated median in [lo, hi] (true when not checked)
};

struct Calibration {
  std::vector<Statistic> rows;
  std::vector<std::string> hover_sources, pulse_sources;
};

/// Computes each statistic on the real hovers and pulse runs (logs with ground truth) and on the
/// simulator given p: a zero-command firmware hover of hover_s per seed, and each pulse run's
/// commands replayed from its first state per seed.
Calibration calibrate(const Params& p, const std::vector<FlightLog>& hovers, const std::vector<FlightLog>& pulses,
                      const CalibrationOptions& o);

/// The table for docs/simulator.md (Markdown).
std::string markdown(const Calibration& c);

}  // namespace colibri::calibration
