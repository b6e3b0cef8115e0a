// Flight-log trimming (log_trim.hpp).
#include "colibri/core/log_trim.hpp"

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri {

FlightLog trim_log(const FlightLog& log, const LogTrim& trim) {
  if (trim.from_s && trim.to_s && !(*trim.from_s < *trim.to_s))
    throw InputError(log.source + ": trim: --from " + format_double(*trim.from_s) + " s is not before --to " + format_double(*trim.to_s) + " s");
  std::size_t first = 0, last = log.rows.size();  // [first, last)
  auto in_window = [&](const LogRow& r) { return (!trim.from_s || r.t >= *trim.from_s) && (!trim.to_s || r.t <= *trim.to_s); };
  while (first < last && !in_window(log.rows[first])) ++first;
  while (last > first && !in_window(log.rows[last - 1])) --last;
  if (trim.excitation_only) {
    auto excited = [&](const LogRow& r) {
      return r.has_u && !r.u.isZero() && (!log.groups.link || !r.has_link || airborne_state(r.state));
    };
    while (first < last && !excited(log.rows[first])) ++first;
    while (last > first && !excited(log.rows[last - 1])) --last;
  }
  if (first == last)
    throw InputError(log.source + ": trim leaves no row" +
                     (trim.excitation_only ? " (no non-zero command while the drone is airborne in the window)" : " in the window"));
  FlightLog out;
  out.source = log.source;
  out.groups = log.groups;
  out.rows.assign(log.rows.begin() + static_cast<std::ptrdiff_t>(first), log.rows.begin() + static_cast<std::ptrdiff_t>(last));
  for (const LogEvent& e : log.events)
    if (e.t >= out.rows.front().t && e.t <= out.rows.back().t) out.events.push_back(e);
  return out;
}

}  // namespace colibri
