// The helpers every command group shares (commands.hpp).
#include "commands.hpp"

#include <cmath>

#include <cstdio>
#include <sstream>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/sim/params.hpp"

namespace colibri::apps {

std::string command_line(int argc, char** argv) {
  std::string s = "colibri";
  for (int i = 1; i < argc; ++i) {
    s += ' ';
    s += argv[i];
  }
  return s;
}

Params read_all_params(const std::string& path) {
  Params p = read_params(path);
  if (p.sim) (void)sim::sim_params(p, "the check of the file");
  return p;
}

Params default_file() { return sim::with_default_sim(default_params()); }

Params load_params(const std::string& path) { return path.empty() ? default_file() : read_all_params(path); }

void ensure_parent_dir(const std::filesystem::path& out) {
  if (out.has_parent_path() && !std::filesystem::exists(out.parent_path()))
    throw InputError(out.string() + ": directory " + out.parent_path().string() + " does not exist");
}

// A JSON string literal (quotes, backslashes and control characters escaped).
std::string json_string(const std::string& v) {
  std::string o = "\"";
  for (const char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

// A fresh `meta` for a parameter file this command writes: its time, command line and inputs.
MetaParams new_meta(const std::string& command, std::vector<InputRecord> inputs) {
  MetaParams m;
  m.created = utc_timestamp_now();
  m.command = command;
  m.inputs = std::move(inputs);
  return m;
}

// "1-4" or "1,3,7".
std::string truth_clock_text(double offset_s) {
  return std::string("truth time = log time ") + (offset_s < 0.0 ? "+ " : "- ") + fmt(std::abs(offset_s), 3) + " s";
}

std::vector<std::uint64_t> parse_seeds(const std::string& s) {
  std::vector<std::uint64_t> out;
  auto num = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("--seeds: \"" + s + "\" is not A-B or a comma list of seeds");
    return std::stoull(t);
  };
  const auto dash = s.find('-');
  if (dash != std::string::npos) {
    const auto a = num(s.substr(0, dash)), b = num(s.substr(dash + 1));
    if (b < a || b - a > 1000) throw InputError("--seeds: bad range \"" + s + "\"");
    for (auto k = a; k <= b; ++k) out.push_back(k);
  } else {
    std::stringstream ss(s);
    for (std::string t; std::getline(ss, t, ',');) out.push_back(num(t));
  }
  if (out.empty()) throw InputError("--seeds: no seeds in \"" + s + "\"");
  return out;
}

std::string fmt(double v, int prec) { return format_fixed(v, prec); }

InputRecord hashed_input(const std::string& path) { return {path, sha256_file(path)}; }

std::vector<FlightLog> read_hashed_logs(const std::vector<std::string>& paths, std::vector<InputRecord>& inputs) {
  std::vector<FlightLog> logs;
  for (const auto& f : paths) {
    logs.push_back(read_log(f));
    inputs.push_back(hashed_input(f));
  }
  return logs;
}

int exit_status(flight::EndCause c) {
  switch (c) {
    case flight::EndCause::kCompleted: return 0;
    case flight::EndCause::kStopped: return kExitStopped;
    case flight::EndCause::kBox: return kExitBox;
    case flight::EndCause::kEstimateLost: return kExitEstimateLost;
    case flight::EndCause::kLinkLost: return kExitLinkLost;
    case flight::EndCause::kBattery: return kExitBattery;
    case flight::EndCause::kEmergency: return kExitEmergency;
    case flight::EndCause::kTakeOff: return kExitTakeOff;
    case flight::EndCause::kLinkEnded: return kExitLinkEnded;
    case flight::EndCause::kStalled: return kExitStalled;
  }
  return 1;
}

void add_box_option(CLI::App* c, std::vector<double>& v) {
  c->add_option("--box", v, "xmin,xmax,ymin,ymax,zmin,zmax (m): the estimate outside brakes and lands")->expected(6)->delimiter(',');
}

void add_flight_mode(CLI::App* c, std::string& delay_comp, bool& no_cancel) {
  c->add_option("--delay-compensation", delay_comp,
                "predict over the input delays for: none (the paper's law as printed), vertical (z and yaw) or all")
      ->capture_default_str();
  c->add_flag("--no-disturbance-cancel", no_cancel,
              "leave the filter's disturbance estimate out of the controller's law and predictor");
}

std::optional<flight::Box> checked_box(const std::vector<double>& v, const missions::Mission& m, double duration_s,
                                       const std::string& refusal) {
  if (v.empty()) return std::nullopt;
  const flight::Box box{Vec3(v[0], v[2], v[4]), Vec3(v[1], v[3], v[5])};
  box.validate();
  if (const auto out = flight::mission_outside_box(box, m, duration_s)) throw InputError("--box: " + *out + "; " + refusal);
  return box;
}

std::string excitation_text(const flight::FlightSummary& s, const std::string& out) {
  std::ostringstream o;
  o << "excited " << fmt(s.excited_s, 1) << " s at amplitude " << fmt(s.excitation_amplitude, 3) << "; sign changes";
  for (std::size_t a = 0; a < 4; ++a) o << " u_" << kAxisNames[a] << " " << s.sign_changes[a];
  o << "; levels dropped by the guards";
  for (std::size_t a = 0; a < 4; ++a) o << " u_" << kAxisNames[a] << " " << s.excitation_guarded[a];
  // Held on the estimate, the commands answer the air's wander: output error fits z and yaw low.
  o << "\nidentify it as a closed-loop flight: colibri ident " << out << " --disturbance --out model.yaml (docs/ident.md)";
  return o.str();
}

}  // namespace colibri::apps
