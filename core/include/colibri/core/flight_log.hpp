// Flight log, version 1: the CSV every stage writes and reads (docs/formats.md).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "colibri/core/types.hpp"

namespace colibri {

/// Which optional column groups a log carries; a group is present whole or not at all.
struct LogGroups {
  bool vis = false;    ///< vis_t, vis_x, vis_y
  bool est = false;    ///< est_x ... est_yawrate
  bool ref = false;    ///< ref_x, ref_y, ref_z, ref_yaw
  bool gt = false;     ///< gt_x ... gt_yawrate
  bool link = false;   ///< seq, t_rx, state: how the sample came over the drone's link
  bool event = false;  ///< event
  bool mark = false;   ///< vis_yaw: the heading the mark's pose gave with each fix
  bool operator==(const LogGroups&) const = default;
};

/// The drone states a log's `state` column holds (docs/formats.md): the AR.Drone's major control
/// states by name, and "emergency" whenever the drone reports one.
inline constexpr const char* kDroneStates[] = {"init", "landed", "taking-off", "flying", "hovering", "landing", "emergency", "other"};
/// Whether the drone flies under command in that state ("flying" or "hovering").
inline bool airborne_state(std::string_view state) { return state == "flying" || state == "hovering"; }

/// One row: the navdata sample of time t, the command in force from t, and the optional groups.
struct LogRow {
  double t = 0.0;          ///< s, strictly increasing within a log
  Vec4 u = Vec4::Zero();   ///< [u_vx, u_vy, u_z, u_yaw] in force from t, each in [-1, 1]
  bool has_u = true;       ///< false: no command recorded (imported navdata-only captures); u is zero
  NavSample nav;           ///< vx, vy (body, m/s), z (m), roll, pitch, yaw (rad) as reported
  bool has_vis = false;    ///< a new visual fix arrived with this row
  VisualFix vis;           ///< capture time and world position of that fix
  /// rad, world frame: the body's heading from the mark's pose in that fix's image (the heading
  /// offset's measurement, runtime/estimation); only with a fix, and not every fix has one (the
  /// simulator's geometric fixes do not).
  std::optional<double> vis_yaw;
  bool has_est = false;
  Vec8 est = Vec8::Zero(); ///< filter estimate, eq. (5) order, world frame
  bool has_ref = false;
  Vec4 ref = Vec4::Zero(); ///< desired [x, y, z, yaw], world frame
  bool has_gt = false;
  Vec8 gt = Vec8::Zero();  ///< ground truth, eq. (5) order, world frame
  bool has_link = false;
  std::uint32_t seq = 0;   ///< the navdata packet's sequence number
  double t_rx = 0.0;       ///< s, its arrival on the ground station's clock (t is the drone's clock)
  std::string state;       ///< the drone's state then (drone_state_name: landed, flying, ...)
  std::string event;       ///< free text, empty when nothing happened
  /// false: an event row (LogReader only), with t and event and nothing else; read_log moves
  /// those into FlightLog::events.
  bool has_nav = true;
};

/// Something that happened with no navdata sample to log it with (a link gone silent, the end).
struct LogEvent {
  double t = 0.0;  ///< s, on the log's clock
  std::string text;
};

/// A whole log in memory.
struct FlightLog {
  std::string source;  ///< file it came from, for messages
  LogGroups groups;
  std::vector<LogRow> rows;    ///< the navdata rows
  std::vector<LogEvent> events;  ///< the event rows, by time
};

/// Streaming reader: holds one row at a time. Every error is an InputError that names the file,
/// the line and the column ("flight.csv:12:5: column 'vx': not a number: \"abc\"").
class LogReader {
 public:
  explicit LogReader(const std::filesystem::path& path);
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  const LogGroups& groups() const { return groups_; }
  /// Reads the next row into `row`; returns false at the end of the file.
  bool next(LogRow& row);
  /// 1-based number of the last line read.
  std::size_t line() const { return line_no_; }
  /// Length in bytes of the last line read, with its line break.
  std::size_t line_bytes() const { return line_.size() + 1; }

 private:
  [[noreturn]] void fail(std::size_t field, const std::string& msg) const;
  double number(std::size_t field, bool allow_empty, bool* empty) const;
  void split(const std::string& line);
  // The next data line into line_; false at the end (blank lines only there).
  bool read_line();
  // n cells of a group from column index `first` into out: all filled (true) or all empty.
  bool group(int first, int n, double* out) const;

  std::string name_;
  std::ifstream in_;
  LogGroups groups_;
  std::vector<std::string> header_;
  std::vector<int> col_;  // column index of each known field, -1 when absent
  std::string line_;
  std::vector<std::string_view> fields_;
  std::vector<std::string> unquoted_;  // storage for fields that were quoted
  std::size_t line_no_ = 0;
  std::size_t rows_ = 0;
  double last_t_ = 0.0;
  std::size_t last_t_line_ = 0;
};

/// Reads a whole log (see LogReader for the errors).
FlightLog read_log(const std::filesystem::path& path);

/// The flight log with the gt group of `truth` (the emulator's own log, same clock): each row takes
/// the truth row nearest its t. Throws InputError naming both files when truth has no gt group or
/// a row has no truth row within tolerance_s (s).
FlightLog with_truth(const FlightLog& flight, const FlightLog& truth, double tolerance_s);

struct LogWriterOptions {
  int precision = 9;              ///< significant digits of every value but t and vis_t (exact)
  double flush_interval_s = 0.1;  ///< s of log time between flushes to the operating system
};

/// Streaming writer. Rows go to `<path>.partial`, flushed at least every flush_interval_s of log
/// time, so a killed process leaves a readable log up to its last moments there; close() renames
/// it to `path`. A file already at `path` is replaced only by a complete log. Rows must come with
/// increasing t.
class LogWriter {
 public:
  LogWriter(const std::filesystem::path& path, const LogGroups& groups, LogWriterOptions opt = {});
  /// Without close(): flushes what it has into `<path>.partial` and leaves `path` untouched.
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(const LogRow& row);
  /// An event row: t (rounded to the microsecond) and the event, nothing else; at 1 us after the
  /// last row when t is not later. Needs the event group.
  void write_event(double t, const std::string& event);
  /// s: the time of the last row written.
  std::optional<double> last_t() const { return last_t_; }
  /// Flushes, closes and renames the log into place; throws InputError on a write error.
  void close();
  /// Where rows go until close().
  const std::filesystem::path& partial_path() const { return partial_; }
  /// Bytes written but not yet flushed (a flush every 0.1 s of rows).
  std::size_t buffered() const { return buf_.size(); }

 private:
  std::filesystem::path path_;
  std::filesystem::path partial_;
  LogGroups groups_;
  LogWriterOptions opt_;
  std::FILE* f_ = nullptr;
  std::string buf_;
  double last_flush_t_ = -1e300;
  std::optional<double> last_t_;
};

/// Writes a whole log with its groups (through LogWriter: complete or not at all at `path`).
void write_log(const std::filesystem::path& path, const FlightLog& log);

/// Column names of the header the writer emits for these groups, in order.
std::vector<std::string> log_columns(const LogGroups& groups);

}  // namespace colibri
