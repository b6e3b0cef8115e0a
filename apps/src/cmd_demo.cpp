// `colibri demo`: the main job.
#include "commands.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>
#include <unistd.h>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/apps/cli.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/report/demo_report.hpp"
#include "colibri/report/flight_figures.hpp"

namespace colibri::apps {
namespace {

// When the demo began: its progress lines show the time since.
std::chrono::steady_clock::time_point demo_start = std::chrono::steady_clock::now();

// "demo [m:ss]: ", the demo's progress prefix.
std::string demo_prefix() {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now() - demo_start).count();
  char b[32];
  std::snprintf(b, sizeof b, "demo [%lld:%02lld]: ", static_cast<long long>(s / 60), static_cast<long long>(s % 60));
  return b;
}

// Runs one colibri command line as if typed (the demo chains the real commands, not copies).
void run_step(const std::vector<std::string>& args) {
  std::vector<std::string> a{"colibri"};
  a.insert(a.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& x : a) argv.push_back(x.data());
  std::string line;
  for (const auto& x : a) line += (line.empty() ? "" : " ") + x;
  std::cerr << demo_prefix() << line << "\n";
  if (run(static_cast<int>(argv.size()), argv.data()) != 0) throw std::runtime_error("demo: step failed: " + line);
}

void run_demo(const std::string& dir_s, std::uint64_t seed, bool in_process, const std::string& cmdline) {
  demo_start = std::chrono::steady_clock::now();
  const std::filesystem::path dir(dir_s);
  std::filesystem::create_directories(dir);
  auto path = [&](const std::string& f) { return (dir / f).string(); };
  // 1. identification flights on the ardrone plant (one to fit, one held out)
  run_step({"simulate", "excite", "--plant", "ardrone", "--duration", "90", "--seed", "1", "--out", path("excite_train.csv")});
  run_step({"simulate", "excite", "--plant", "ardrone", "--duration", "60", "--seed", "2", "--out", path("excite_valid.csv")});
  // 2. identification, with the Fig. 2 report
  run_step({"ident", path("excite_train.csv"), "--validate", path("excite_valid.csv"), "--out", path("model.yaml"), "--report",
            path("ident")});
  // 3. tuning: the filter's noise from a flight's innovations (no truth needed), then the gains in
  // closed-loop simulation of the identified model (shorter flights and fewer candidates than the
  // command's defaults, to keep the demo within minutes)
  run_step({"simulate", "circle", "--params", path("model.yaml"), "--geometric", "--seed", "101", "--out", path("filter_flight.csv")});
  run_step({"tune", "filter", path("filter_flight.csv"), "--params", path("model.yaml"), "--objective", "nll", "--max-evals", "150",
            "--out", path("filter.yaml")});
  run_step({"tune", "gains", "--params", path("filter.yaml"), "--duration", "30", "--max-evals", "100", "--out", path("tuned.yaml")});
  // 4. the paper's four experiments with the tuned parameter file, each reported; the circle and
  // the eight also with the untuned one. Each flies `colibri fly` against the emulator in lockstep
  // (the AR.Drone's protocol on loopback: AT commands, navdata, H.264 video), the emulator's truth
  // then joined to the log; or, with in_process, `colibri simulate` (the same runtime, no protocol).
  const std::string seed_s = std::to_string(seed);
  auto fly_experiment = [&](const std::string& m, const std::string& params, const std::string& out) {
    if (in_process) {
      run_step({"simulate", m, "--params", params, "--seed", seed_s, "--out", path(out + ".csv")});
      return;
    }
    emulator::EmulatorOptions eo;
    eo.port_base = 31000 + static_cast<int>(::getpid() % 1000) * 3;
    eo.set_mission(*missions::builtin(m));
    eo.seed = seed;
    eo.lockstep = true;
    eo.truth_log = path(out + "_truth.csv");
    std::cerr << demo_prefix() << "colibri emulate --lockstep --mission " << m << " --seed " << seed_s << " --port-base " << eo.port_base
              << " --truth " << eo.truth_log << " (on a thread)\n";
    std::atomic<bool> stop{false};
    std::exception_ptr drone_failed, fly_failed;
    const Params ep = read_all_params(params);
    std::thread drone([&] {
      try {
        emulator::run_emulator(ep, eo, stop);
      } catch (...) {
        drone_failed = std::current_exception();
      }
    });
    try {
      run_step({"fly", m, "--params", params, "--drone", "127.0.0.1", "--port-base", std::to_string(eo.port_base), "--lockstep",
                "--out", path(out + "_link.csv")});
    } catch (...) {
      fly_failed = std::current_exception();
    }
    stop = true;
    drone.join();
    // The emulator's failure (a port taken, say) is the cause of the flight's.
    for (const std::exception_ptr& e : {drone_failed, fly_failed})
      if (e) std::rethrow_exception(e);
    run_step({"log", "add-truth", path(out + "_link.csv"), "--truth", eo.truth_log, "--out", path(out + ".csv")});
  };
  const std::vector<std::string> experiments = {"hover", "waypoints", "circle", "eight"};
  std::map<std::string, report::FlightFigures> figs;
  for (const auto& m : experiments) {
    fly_experiment(m, path("tuned.yaml"), m);
    run_step({"report", path(m + ".csv"), "--out", path(m)});
    figs[m] = report::analyse(read_log(path(m + ".csv")), 5.0);
  }
  for (const std::string m : {"circle", "eight"}) {
    fly_experiment(m, path("model.yaml"), m + "_untuned");
    figs[m + "_untuned"] = report::analyse(read_log(path(m + "_untuned.csv")), 5.0);
  }
  // 4. the report that joins them
  std::cout << report::write_demo_report(dir, figs, in_process, cmdline) << "report: " << (dir / "report.md").string() << "\n";
  std::cerr << demo_prefix() << "done\n";
}

struct DemoCommands {
  std::string cmdline;
  std::string demo_dir = "out/demo";
  std::uint64_t demo_seed = 1;
  CLI::App* demo = nullptr;
  bool demo_in_process = false;
  void add(CLI::App& app);
};

void DemoCommands::add(CLI::App& app) {
  demo = app.add_subcommand(
      "demo", "The main job: identification flights, identification, the paper's four experiments flown and reported");
  demo->add_option("--dir", demo_dir, "where the outputs go")->capture_default_str();
  demo->add_option("--seed", demo_seed, "seed of the experiments' flights")->capture_default_str();
  demo->add_flag("--in-process", demo_in_process,
                 "fly the experiments in the in-process simulator (colibri simulate) instead of against the emulator");
  demo->callback([&] { run_demo(demo_dir, demo_seed, demo_in_process, cmdline); });
}

}  // namespace

std::shared_ptr<void> add_demo_commands(CLI::App& app, const std::string& cmdline) { return make_group<DemoCommands>(app, cmdline); }

}  // namespace colibri::apps
