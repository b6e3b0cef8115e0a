// Flight log version 1: the streaming CSV reader (docs/formats.md); the writer is in flight_log_write.cpp.
#include "colibri/core/flight_log.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri {
namespace {

enum Group : int { kRequired = 0, kVis, kEst, kRef, kGt, kLink, kEvent, kMark, kGroups };

struct Field {
  const char* name;
  Group group;
};

// Every column the format knows, in the order the writer emits them.
constexpr std::array<Field, 39> kFields = {{
    {"t", kRequired},        {"u_vx", kRequired},     {"u_vy", kRequired},    {"u_z", kRequired},
    {"u_yaw", kRequired},    {"vx", kRequired},       {"vy", kRequired},      {"z", kRequired},
    {"roll", kRequired},     {"pitch", kRequired},    {"yaw", kRequired},     {"vis_t", kVis},
    {"vis_x", kVis},         {"vis_y", kVis},         {"est_x", kEst},        {"est_y", kEst},
    {"est_z", kEst},         {"est_yaw", kEst},       {"est_vx", kEst},       {"est_vy", kEst},
    {"est_vz", kEst},        {"est_yawrate", kEst},   {"ref_x", kRef},        {"ref_y", kRef},
    {"ref_z", kRef},         {"ref_yaw", kRef},       {"gt_x", kGt},          {"gt_y", kGt},
    {"gt_z", kGt},           {"gt_yaw", kGt},         {"gt_vx", kGt},         {"gt_vy", kGt},
    {"gt_vz", kGt},          {"gt_yawrate", kGt},     {"seq", kLink},         {"t_rx", kLink},
    {"state", kLink},        {"event", kEvent},       {"vis_yaw", kMark},
}};
constexpr std::size_t kNumFields = kFields.size();

// Field indices, by position in kFields.
constexpr int kT = 0, kU = 1, kNav = 5, kVisT = 11, kEstFirst = 14, kRefFirst = 22, kGtFirst = 26,
              kSeq = 34, kTrx = 35, kState = 36, kEventField = 37, kVisYaw = 38;

bool group_on(const LogGroups& g, Group grp) {
  switch (grp) {
    case kRequired: return true;
    case kVis: return g.vis;
    case kEst: return g.est;
    case kRef: return g.ref;
    case kGt: return g.gt;
    case kLink: return g.link;
    case kEvent: return g.event;
    case kMark: return g.mark;
    default: return false;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<std::string> log_columns(const LogGroups& groups) {
  std::vector<std::string> cols;
  for (std::size_t i = 0; i < kNumFields; ++i)
    if (group_on(groups, kFields[i].group)) cols.emplace_back(kFields[i].name);
  return cols;
}

LogReader::LogReader(const std::filesystem::path& path) : name_(path.string()), col_(kNumFields, -1) {
  in_.open(path, std::ios::binary);
  if (!in_) throw InputError(name_ + ": cannot open the file");
  if (!std::getline(in_, line_)) throw InputError(name_ + ": empty file (no header row)");
  line_no_ = 1;
  if (trim(line_).empty()) throw InputError(name_ + ":1: empty header row");
  split(line_);
  std::unordered_map<std::string_view, std::size_t> known;
  for (std::size_t i = 0; i < kNumFields; ++i) known.emplace(kFields[i].name, i);
  for (std::size_t c = 0; c < fields_.size(); ++c) header_.emplace_back(trim(fields_[c]));
  for (std::size_t c = 0; c < header_.size(); ++c) {
    if (header_[c].empty()) fail(c, "empty column name in the header");
    auto it = known.find(header_[c]);
    if (it == known.end()) continue;  // unknown extra columns are allowed and ignored
    if (col_[it->second] >= 0) fail(c, "column '" + header_[c] + "' appears twice in the header");
    col_[it->second] = static_cast<int>(c);
  }
  std::array<int, kGroups> have{}, total{};
  for (std::size_t i = 0; i < kNumFields; ++i) {
    ++total[kFields[i].group];
    if (col_[i] >= 0) ++have[kFields[i].group];
  }
  for (std::size_t i = 0; i < kNumFields; ++i) {
    const Group g = kFields[i].group;
    if (col_[i] >= 0) continue;
    if (g == kRequired)
      throw InputError(name_ + ":1: missing required column '" + kFields[i].name + "'");
    if (have[g] > 0)
      throw InputError(name_ + ":1: missing column '" + kFields[i].name +
                       "': the other columns of its group are present, and a group is whole or absent");
  }
  groups_.vis = have[kVis] == total[kVis];
  groups_.est = have[kEst] == total[kEst];
  groups_.ref = have[kRef] == total[kRef];
  groups_.gt = have[kGt] == total[kGt];
  groups_.link = have[kLink] == total[kLink];
  groups_.event = have[kEvent] == total[kEvent];
  groups_.mark = have[kMark] == total[kMark];
  if (groups_.mark && !groups_.vis) throw InputError(name_ + ":1: column 'vis_yaw' without the visual fix's columns (vis_t, vis_x, vis_y)");
}

void LogReader::fail(std::size_t field, const std::string& msg) const {
  throw InputError(name_ + ":" + std::to_string(line_no_) + ":" + std::to_string(field + 1) + ": " +
                   msg);
}

void LogReader::split(const std::string& line) {
  fields_.clear();
  std::string_view s(line);
  if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
  if (s.find('"') == std::string_view::npos) {
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = s.find(',', start);
      if (comma == std::string_view::npos) {
        fields_.push_back(s.substr(start));
        break;
      }
      fields_.push_back(s.substr(start, comma - start));
      start = comma + 1;
    }
    return;
  }
  // Quoted fields (RFC 4180 within one line: "" is a literal quote). Only free-text columns such as
  // `event` need quotes; the unquoted text is kept in unquoted_.
  unquoted_.clear();
  unquoted_.reserve(s.size());
  std::size_t i = 0;
  std::vector<std::string_view> out;
  std::vector<std::size_t> quoted_idx;
  while (true) {
    if (i < s.size() && s[i] == '"') {
      std::string text;
      ++i;
      bool closed = false;
      while (i < s.size()) {
        if (s[i] == '"') {
          if (i + 1 < s.size() && s[i + 1] == '"') {
            text.push_back('"');
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        text.push_back(s[i++]);
      }
      if (!closed) fail(out.size(), "unterminated quoted field");
      if (i < s.size() && s[i] != ',') fail(out.size(), "text after a closing quote");
      unquoted_.push_back(std::move(text));
      quoted_idx.push_back(out.size());
      out.emplace_back();
    } else {
      const std::size_t comma = s.find(',', i);
      const std::size_t end = comma == std::string_view::npos ? s.size() : comma;
      out.push_back(s.substr(i, end - i));
      i = end;
    }
    if (i >= s.size()) break;
    ++i;  // skip the comma
    if (i == s.size()) {
      out.emplace_back();
      break;
    }
  }
  for (std::size_t k = 0; k < quoted_idx.size(); ++k) out[quoted_idx[k]] = unquoted_[k];
  fields_ = std::move(out);
}

double LogReader::number(std::size_t field, bool allow_empty, bool* empty) const {
  const std::string_view cell = trim(fields_[field]);
  if (cell.empty()) {
    if (allow_empty) {
      *empty = true;
      return 0.0;
    }
    fail(field, "column '" + header_[field] + "': empty cell in a required column");
  }
  if (empty) *empty = false;
  double v = 0.0;
  const char* first = cell.data();
  if (*first == '+') ++first;  // from_chars does not accept a leading plus sign
  const auto r = std::from_chars(first, cell.data() + cell.size(), v);
  if (r.ec == std::errc::result_out_of_range)
    fail(field, "column '" + header_[field] + "': number out of range: \"" + std::string(cell) + "\"");
  if (r.ec != std::errc() || r.ptr != cell.data() + cell.size())
    fail(field, "column '" + header_[field] + "': not a number: \"" + std::string(cell) + "\"");
  if (!std::isfinite(v))
    fail(field, "column '" + header_[field] + "': value is not finite: \"" + std::string(cell) + "\"");
  return v;
}

bool LogReader::read_line() {
  for (;;) {
    if (!std::getline(in_, line_)) {
      if (in_.bad()) throw InputError(name_ + ": read error after line " + std::to_string(line_no_));
      if (rows_ == 0) throw InputError(name_ + ":" + std::to_string(line_no_) + ": header but no data rows");
      return false;
    }
    ++line_no_;
    if (!trim(line_).empty()) break;
    // A blank line is only tolerated at the very end of the file.
    const std::size_t blank = line_no_;
    std::string rest;
    while (std::getline(in_, rest)) {
      ++line_no_;
      if (!trim(rest).empty()) {
        line_no_ = blank;
        fail(0, "blank line inside the log");
      }
    }
    if (rows_ == 0) throw InputError(name_ + ":" + std::to_string(blank) + ": header but no data rows");
    return false;
  }
  return true;
}

// An optional group's cells in one row are all empty (nothing this row) or all filled.
bool LogReader::group(int first, int n, double* out) const {
  int empties = 0;
  for (int k = 0; k < n; ++k) {
    bool e = false;
    out[k] = number(static_cast<std::size_t>(col_[first + k]), true, &e);
    empties += e ? 1 : 0;
  }
  if (empties != 0 && empties != n) {
    for (int k = 0; k < n; ++k)
      if (trim(fields_[static_cast<std::size_t>(col_[first + k])]).empty())
        fail(static_cast<std::size_t>(col_[first + k]),
             "column '" + std::string(kFields[static_cast<std::size_t>(first + k)].name) +
                 "': empty while other columns of its group are filled");
  }
  return empties == 0;
}

bool LogReader::next(LogRow& row) {
  if (!read_line()) return false;
  split(line_);
  if (fields_.size() != header_.size())
    fail(std::min(fields_.size(), header_.size()) - 1,
         "expected " + std::to_string(header_.size()) + " fields as in the header, found " +
             std::to_string(fields_.size()));
  auto req = [&](int f) { return number(static_cast<std::size_t>(col_[f]), false, nullptr); };
  row.t = req(kT);
  if (rows_ > 0 && !(row.t > last_t_))
    fail(static_cast<std::size_t>(col_[kT]),
         "column 't': time " + std::string(trim(fields_[static_cast<std::size_t>(col_[kT])])) +
             " does not increase (line " + std::to_string(last_t_line_) + " has " +
             format_double(last_t_) + ")");
  // The command cells are all filled, or all empty (no command recorded).
  int u_empty = 0;
  for (int a = 0; a < 4; ++a) {
    bool e = false;
    row.u(a) = number(static_cast<std::size_t>(col_[kU + a]), true, &e);
    u_empty += e ? 1 : 0;
  }
  if (u_empty != 0 && u_empty != 4)
    for (int a = 0; a < 4; ++a)
      if (trim(fields_[static_cast<std::size_t>(col_[kU + a])]).empty())
        fail(static_cast<std::size_t>(col_[kU + a]),
             "column '" + std::string(kFields[static_cast<std::size_t>(kU + a)].name) +
                 "': empty while other command columns are filled");
  row.has_u = u_empty == 0;
  for (int a = 0; a < 4; ++a) {
    if (std::abs(row.u(a)) > 1.0)
      fail(static_cast<std::size_t>(col_[kU + a]),
           "column '" + std::string(kFields[static_cast<std::size_t>(kU + a)].name) +
               "': command outside [-1, 1]");
  }
  // An event row: no command and no navdata, only the time and the event (docs/formats.md).
  auto cell_empty = [&](int f) { return trim(fields_[static_cast<std::size_t>(col_[f])]).empty(); };
  bool nav_empty = u_empty == 4 && groups_.event && !cell_empty(kEventField);
  for (int k = 0; k < 6 && nav_empty; ++k) nav_empty = cell_empty(kNav + k);
  row.has_nav = !nav_empty;
  row.nav = NavSample{};
  row.nav.t = row.t;
  if (row.has_nav) {
    row.nav.vx_b = req(kNav + 0);
    row.nav.vy_b = req(kNav + 1);
    row.nav.z = req(kNav + 2);
    row.nav.roll = req(kNav + 3);
    row.nav.pitch = req(kNav + 4);
    row.nav.yaw = req(kNav + 5);
  }

  row.has_vis = false;
  if (groups_.vis) {
    double v[3];
    row.has_vis = group(kVisT, 3, v);
    if (row.has_vis) {
      if (v[0] > row.t)
        fail(static_cast<std::size_t>(col_[kVisT]), "column 'vis_t': capture time after the row's time");
      row.vis = VisualFix{v[0], v[1], v[2]};
    }
  }
  row.vis_yaw.reset();
  if (groups_.mark) {
    // The mark's heading comes with its fix, or not at all.
    bool empty = false;
    const std::size_t c_yaw = static_cast<std::size_t>(col_[kVisYaw]);
    const double yaw = number(c_yaw, true, &empty);
    if (!empty && !row.has_vis) fail(c_yaw, "column 'vis_yaw': a heading on a row without a visual fix");
    if (!empty) row.vis_yaw = yaw;
  }
  row.has_est = groups_.est && group(kEstFirst, 8, row.est.data());
  row.has_ref = groups_.ref && group(kRefFirst, 4, row.ref.data());
  row.has_gt = groups_.gt && group(kGtFirst, 8, row.gt.data());
  row.has_link = false;
  row.state.clear();
  if (groups_.link) {
    const std::size_t c_state = static_cast<std::size_t>(col_[kState]);
    const std::string_view state = trim(fields_[c_state]);
    double v[2];
    row.has_link = group(kSeq, 2, v);
    if (row.has_link != !state.empty())
      fail(row.has_link ? c_state : static_cast<std::size_t>(col_[kSeq]),
           row.has_link ? "column 'state': empty while seq and t_rx are filled" : "column 'seq': empty while state is filled");
    if (row.has_link) {
      if (!(v[0] >= 0.0 && v[0] <= 4294967295.0 && v[0] == std::floor(v[0])))
        fail(static_cast<std::size_t>(col_[kSeq]), "column 'seq': not a 32-bit sequence number");
      row.seq = static_cast<std::uint32_t>(v[0]);
      row.t_rx = v[1];
      row.state = std::string(state);
    }
  }
  if (groups_.event)
    row.event = std::string(trim(fields_[static_cast<std::size_t>(col_[kEventField])]));
  else
    row.event.clear();
  last_t_ = row.t;
  last_t_line_ = line_no_;
  ++rows_;
  return true;
}

FlightLog read_log(const std::filesystem::path& path) {
  LogReader reader(path);
  FlightLog log;
  log.source = path.string();
  log.groups = reader.groups();
  // Rows are read in place at the back of the vector, which is sized once from the file's length
  // over the first row's: no copy per row, and no regrowth for logs of regular rows.
  log.rows.emplace_back();
  bool more = reader.next(log.rows.back());
  if (more) {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(path, ec);
    if (!ec) log.rows.reserve(static_cast<std::size_t>(1.05 * static_cast<double>(bytes) /
                                                       static_cast<double>(reader.line_bytes())) + 16);
  }
  while (more) {
    if (!log.rows.back().has_nav) {
      log.events.push_back({log.rows.back().t, std::move(log.rows.back().event)});
      log.rows.pop_back();
    }
    log.rows.emplace_back();
    more = reader.next(log.rows.back());
  }
  log.rows.pop_back();
  if (log.rows.empty()) throw InputError(log.source + ": only event rows, no navdata row");
  return log;
}

FlightLog with_truth(const FlightLog& flight, const FlightLog& truth, double tolerance_s) {
  if (!truth.groups.gt) throw InputError(truth.source + ": no gt_* columns, so no truth to add to " + flight.source);
  FlightLog out = flight;
  out.groups.gt = true;
  std::size_t j = 0;  // both logs' times increase: one pass
  for (LogRow& r : out.rows) {
    while (j + 1 < truth.rows.size() && std::abs(truth.rows[j + 1].t - r.t) <= std::abs(truth.rows[j].t - r.t)) ++j;
    if (truth.rows.empty() || !(std::abs(truth.rows[j].t - r.t) <= tolerance_s))
      throw InputError(flight.source + ": the row at t = " + format_double(r.t) + " s has no row of " + truth.source + " within " +
                       format_double(1e3 * tolerance_s) + " ms");
    r.has_gt = true;
    r.gt = truth.rows[j].gt;
  }
  return out;
}

}  // namespace colibri
