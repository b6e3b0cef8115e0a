// The command line's groups and the helpers they share. Each group (cmd_*.cpp) registers its
// subcommands on the app and returns what owns their options' storage, which must outlive parsing.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/apps/cli.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/flight/safety.hpp"
#include "colibri/missions/mission.hpp"

namespace colibri::apps {

/// "colibri ARG..." as typed, for `meta` and the reports.
std::string command_line(int argc, char** argv);
/// The parameter file at path, every section read strictly, the simulator's too (a bad key in
/// `sim` is reported by whichever command reads the file).
Params read_all_params(const std::string& path);
/// The whole default file: the runtime's sections and the simulator's.
Params default_file();
/// The parameter file at path (read_all_params), or the defaults when path is empty.
Params load_params(const std::string& path);
/// Throws InputError when the directory out is to go in does not exist.
void ensure_parent_dir(const std::filesystem::path& out);
/// A JSON string literal (quotes, backslashes and control characters escaped).
std::string json_string(const std::string& v);
/// A fresh `meta` for a parameter file this command writes: its time, command line and inputs.
MetaParams new_meta(const std::string& command, std::vector<InputRecord> inputs);
/// "1-4" or "1,3,7".
std::vector<std::uint64_t> parse_seeds(const std::string& s);
std::string fmt(double v, int prec = 3);
/// "log time - 0.095 s" (or "+ ..."): where a second clock's time lies, for an offset found by
/// importers::align_altitude.
std::string truth_clock_text(double offset_s);
/// A file this command reads, with its SHA-256, for `meta`.
InputRecord hashed_input(const std::string& path);
/// Reads every log and records it (path, SHA-256) in inputs, so that bad input fails before any
/// work and the hashes are of what was read.
std::vector<FlightLog> read_hashed_logs(const std::vector<std::string>& paths, std::vector<InputRecord>& inputs);
/// `--box xmin,xmax,ymin,ymax,zmin,zmax` on c, into v.
void add_box_option(CLI::App* c, std::vector<double>& v);
/// How the runtime's controller flies, on c: `--delay-compensation` into delay_comp (for
/// flight::parse_delay_compensation) and `--no-disturbance-cancel` into no_cancel.
void add_flight_mode(CLI::App* c, std::string& delay_comp, bool& no_cancel);
/// The box v names (none when v is empty), checked against m flown for duration_s: InputError when
/// the mission's start point or reference leaves it, the message ending with `refusal`.
std::optional<flight::Box> checked_box(const std::vector<double>& v, const missions::Mission& m, double duration_s,
                                       const std::string& refusal);
/// The box `fly excite`'s refusal offers for the excite mission's hold at (0, 0, 1.2) m, 2.5 m
/// from the default mark: what its flights need (docs/ident.md), with margin.
inline constexpr const char* kExciteBox = "-1.2,1.2,-1.2,1.2,0.3,2.2";
/// Two lines on an identification flight written to `out`: time excited, amplitude, per channel
/// the sign changes and the levels the guards dropped; then how to identify it.
std::string excitation_text(const flight::FlightSummary& s, const std::string& out);

/// Thrown by a command to end with `status`, after printing `message` (one line, on stdout) as
/// the last thing it says; cli.cpp maps it.
struct CommandExit {
  int status;
  std::string message;
};

/// A group G (its options as members, `cmdline`, and add(app) registering its subcommands) made
/// and registered; the pointer owns it.
template <class G>
std::shared_ptr<void> make_group(CLI::App& app, const std::string& cmdline) {
  auto g = std::make_shared<G>();
  g->cmdline = cmdline;
  g->add(app);
  return g;
}

std::shared_ptr<void> add_params_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_log_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_simulate_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_ident_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_tune_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_report_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_emulate_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_fly_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_link_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_import_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_navdata_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_vision_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_demo_commands(CLI::App& app, const std::string& cmdline);
std::shared_ptr<void> add_view_commands(CLI::App& app, const std::string& cmdline);

}  // namespace colibri::apps
