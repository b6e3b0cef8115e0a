// Other tools' logs into flight log v1: a numeric CSV table or a MATLAB file and a column map that
// says, per log column, where it comes from (docs/formats.md, "Column maps").
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "colibri/core/flight_log.hpp"

namespace colibri::importers {

/// A CSV file of numbers under a header line: the shape motion-capture exports and lab scripts write.
struct Table {
  std::string source;               ///< file, for messages
  std::vector<std::string> names;   ///< header, in order
  std::vector<std::vector<double>> columns;  ///< columns[c][r]
  std::vector<std::size_t> lines;   ///< 1-based file line of each row
  std::size_t rows() const { return lines.size(); }
  /// Index of a column, or nullopt.
  std::optional<std::size_t> find(const std::string& name) const;
};

/// Reads a table. Every cell must be a finite number; an error names "file:line:column".
Table read_table(const std::filesystem::path& path);

/// Where one log column comes from.
struct ColumnRule {
  enum class Kind { kColumn, kConstant, kDerivative, kBody };
  Kind kind = Kind::kColumn;
  std::string target;            ///< the log column it fills (u_vx, vx, gt_x, ...)
  int line = 0;                  ///< line of the map, for messages
  // kColumn: scale * sign * value + offset.
  std::string column;
  double scale = 1.0, offset = 0.0;
  // kConstant
  double value = 0.0;
  // kDerivative: d/dt of an earlier target (angles unwrapped first), by a least-squares line
  // through the samples within +-window_s / 2: centred, so no lag, and smoothing over window_s.
  std::string of;
  double window_s = 0.0;
  // kBody: the body-frame x or y component (axis 0 or 1) of the world-frame pair `world`,
  // rotated by minus the yaw target `yaw` (eq. (7) inverted).
  std::array<std::string, 2> world;
  std::string yaw;
  int axis = 0;
};

/// A column map, schema colibri-map/1. The log map (`role` kLog) must give vx, vy, z, roll, pitch
/// and yaw, all four u_* or none, all eight gt_* or none; a truth map gives the eight gt_* only.
struct TableMap {
  enum class Role { kLog, kTruth };
  std::string source;
  Role role = Role::kLog;
  ColumnRule time;               ///< s
  std::vector<ColumnRule> rules; ///< in the map's order; a derived rule reads earlier targets only
};

/// Reads a map; errors name "file:line: key: what".
TableMap read_map(const std::filesystem::path& path, TableMap::Role role);

/// A table under a map: the time and every target's values, row by row.
struct Mapped {
  std::string source;
  std::vector<double> t;                       ///< s, strictly increasing
  std::vector<std::size_t> lines;              ///< the table's line of each row, for messages
  std::vector<std::pair<std::string, std::vector<double>>> values;  ///< by target, the map's order
  std::vector<std::string> notes;              ///< one line per derived target: what and its lag
  const std::vector<double>* get(const std::string& target) const;
};

/// Whether a path names a MATLAB file (.mat, any case).
bool is_mat_file(const std::filesystem::path& path);

/// The series a map reads from a MATLAB file (v5, v7 or v7.3): each `column` a variable, a
/// struct's field (VAR.field.sub) or a matrix's column VAR(:,k) or row VAR(k,:), k from 1, all as
/// long as each other. A sample's place in later messages is its index from 1. Throws InputError
/// naming the file, the variable and the map's line.
Table read_mat(const std::filesystem::path& path, const TableMap& map);

/// read_mat for a .mat, read_table otherwise.
Table read_source(const std::filesystem::path& path, const TableMap& map);

/// Applies the map. Throws InputError naming the table's file and line when time does not
/// increase or a value comes out not finite, and the map's file and line when a column it names
/// is not in the table.
Mapped apply_map(const Table& table, const TableMap& map);

/// The flight log of a log map's table (the gt group when the map has one). Throws InputError
/// naming the table's line when a command lies outside [-1, 1].
FlightLog to_log(const Mapped& m);

/// The gt group of a log's rows that have one, as a truth to line up and add to another log.
Mapped truth_of(const FlightLog& log);

/// How a second clock lines up with the log's: truth time = log time - offset_s.
struct Alignment {
  double offset_s = 0.0;
  double correlation = 0.0;  ///< of the log's z with the truth's gt_z at that offset
  std::size_t overlap = 0;   ///< grid points compared
};

/// The offset within +-max_offset_s that correlates the log's z with the truth's gt_z best (both
/// resampled at 100 Hz, then refined to 1 ms). Throws InputError when the best correlation is under
/// min_correlation (the signals do not line up), naming both files.
Alignment align_altitude(const FlightLog& log, const Mapped& truth, double max_offset_s, double min_correlation);

/// The log with the truth's gt group, linearly interpolated at each row's time minus offset_s
/// (yaw unwrapped before, wrapped after). Rows outside the truth's span have no truth.
FlightLog add_truth(const FlightLog& log, const Mapped& truth, double offset_s);

}  // namespace colibri::importers
