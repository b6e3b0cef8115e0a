// `colibri tune`: tuning with NLopt: the filter over logs, the gains in closed-loop simulation.
#include "commands.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/tuning/filter_tuning.hpp"
#include "colibri/tuning/gain_tuning.hpp"

namespace colibri::apps {
namespace {

struct TuneCommands {
  std::string cmdline;
  CLI::App* tune = nullptr;
  std::vector<std::string> tune_logs, validate_logs;
  std::string tune_params, tune_out, tune_objective = "truth";
  tuning::FilterTuningOptions tfo;
  CLI::App* tfilter = nullptr;
  std::string gains_params, gains_out, gains_missions = "circle,eight,waypoints", gains_seeds = "1-4";
  tuning::GainTuningOptions tgo;
  std::vector<double> gains_model_error{0.2, 0.05};
  bool gains_exact_model = false;
  std::string gains_delay_comp = "vertical", robust_delay_comp = "vertical";
  bool gains_no_cancel = false, robust_no_cancel = false;
  CLI::App* tgains = nullptr;
  std::string robust_params, robust_out;
  std::vector<double> robust_model_error{0.2, 0.05};
  tuning::RobustnessOptions tro;
  CLI::App* trobust = nullptr;
  void add(CLI::App& app);
  void add_robustness();
};

void TuneCommands::add(CLI::App& app) {
  tune = app.add_subcommand("tune", "Tune the parameter file with NLopt (docs/tuning.md)");
  tune->require_subcommand(1);
  tfilter = tune->add_subcommand("filter", "Tune the filter's standard deviations by replaying logs through the runtime's filter");
  tfilter->add_option("LOG", tune_logs, "flight logs (the runtime's, or any with navdata, commands and fixes)")->required();
  tfilter->add_option("--params", tune_params, "parameter file to start from (model and filter sections)")->required();
  tfilter->add_option("--out", tune_out, "parameter file to write (atomically): --params with its filter section tuned")->required();
  tfilter->add_option("--objective", tune_objective, "truth (RMSE against gt_* columns) or nll (innovations' likelihood)")
      ->capture_default_str();
  tfilter->add_option("--validate", validate_logs, "held-out flight logs with truth: the filter before and after, scored on them");
  tfilter->add_option("--algorithm", tfo.algorithm, "NLopt derivative-free algorithm")->capture_default_str();
  tfilter->add_option("--max-evals", tfo.max_evaluations, "largest number of candidates")->capture_default_str();
  tfilter->add_option("--consistency-weight", tfo.consistency_weight,
                      "truth objective: m per squared log ratio of the planar navdata's and the fixes' NIS (0: the RMSE alone)")
      ->capture_default_str();
  tfilter->add_option("--state-weight", tfo.state_weight,
                      "truth objective: m per squared log ratio of each state's error^2 to its variance (0: none)")
      ->capture_default_str();
  tfilter->callback([&] {
    tfo.objective = tuning::parse_objective(tune_objective);
    tfo.validate();
    Params p = read_all_params(tune_params);
    std::vector<InputRecord> inputs{hashed_input(tune_params)};
    const std::vector<FlightLog> logs = read_hashed_logs(tune_logs, inputs);
    const std::vector<FlightLog> held_out = read_hashed_logs(validate_logs, inputs);
    for (const FlightLog& l : held_out)
      if (!l.groups.gt) throw InputError(l.source + ": --validate needs ground truth (gt_* columns) to score the filter on");
    ensure_parent_dir(tune_out);
    const auto r = tuning::tune_filter(logs, p, tfo);
    auto line = [](const char* name, const tuning::ReplayFigures& f) {
      std::ostringstream o;
      o << name << ": ";
      if (f.has_truth)
        o << "position RMSE " << fmt(f.position_rmse, 4) << " m, z " << fmt(f.z_rmse, 4) << " m, yaw " << fmt(f.yaw_rmse, 4)
          << " rad; less their means z " << fmt(f.z_rmse_unbiased, 4) << " m, yaw " << fmt(f.yaw_rmse_unbiased, 4) << " rad; velocity "
          << fmt(f.velocity_rmse, 4) << " m/s (the navdata's own: z " << fmt(f.navdata_z_rmse, 4) << " m, " << fmt(f.navdata_z_rmse_unbiased, 4)
          << " less its mean, velocity " << fmt(f.navdata_velocity_rmse, 4) << " m/s); NEES mean " << fmt(f.nees.mean, 2)
          << " (95 % band " << fmt(f.nees.mean_lo, 2) << "-" << fmt(f.nees.mean_hi, 2) << ", " << fmt(100 * f.nees.share_in_band, 1)
          << " % of samples in band; error^2 / variance x " << fmt(f.state_error_ratio(0), 2) << ", y " << fmt(f.state_error_ratio(1), 2)
          << ", z " << fmt(f.state_error_ratio(2), 2) << ", yaw " << fmt(f.state_error_ratio(3), 2) << ", vx "
          << fmt(f.state_error_ratio(4), 2) << ", vy " << fmt(f.state_error_ratio(5), 2) << ", vz " << fmt(f.state_error_ratio(6), 2)
          << ", yaw rate " << fmt(f.state_error_ratio(7), 2) << "); ";
      o << "navdata NIS mean " << fmt(f.nav_nis.mean, 2) << " (band " << fmt(f.nav_nis.mean_lo, 2) << "-" << fmt(f.nav_nis.mean_hi, 2)
        << ", " << fmt(100 * f.nav_nis.share_in_band, 1) << " % in band; z " << fmt(f.nav_z_nis.mean, 2) << " of 1, yaw and velocity "
        << fmt(f.nav_planar_nis.mean, 2) << " of 3), ";
      if (f.fix_nis.n == 0)
        o << "no visual fixes";
      else
        o << "visual NIS mean " << fmt(f.fix_nis.mean, 2) << " (band " << fmt(f.fix_nis.mean_lo, 2) << "-" << fmt(f.fix_nis.mean_hi, 2)
          << ", " << fmt(100 * f.fix_nis.share_in_band, 1) << " % in band)";
      o << "; nll " << fmt(f.nll, 4) << "\n";
      return o.str();
    };
    std::optional<tuning::Validation> v;
    if (!held_out.empty()) v = tuning::validate_filter(held_out, p, r);
    p.filter = r.tuned;
    p.meta = new_meta(cmdline, inputs);
    p.meta.figures = tuning::meta_figures(r, tfo, v);
    for (const auto& h : r.held) {
      std::cerr << "tune filter: " << h << " kept at its value: no log holds a visual fix to observe it\n";
      p.meta.warnings.push_back(h + " not tuned: no visual fix in the logs");
    }
    write_params(tune_out, p);
    std::cout << line("before", r.before) << line("after", r.after);
    if (v) std::cout << line("held out, before", v->before) << line("held out, after", v->after);
    std::cout << "objective " << tune_objective << ": " << fmt(r.cost_before, 5) << " -> " << fmt(r.cost_after, 5) << " in "
              << r.evaluations << " candidates, " << r.replays << " replays (" << tfo.algorithm << "); wrote " << tune_out << "\n";
  });

  tgains = tune->add_subcommand("gains", "Tune kp and kd in closed-loop simulation over missions and seeds");
  tgains->add_option("--params", gains_params, "parameter file to start from (model and controller sections)")->required();
  tgains->add_option("--out", gains_out, "parameter file to write (atomically): --params with its controller tuned")->required();
  tgains->add_option("--missions", gains_missions, "comma-separated builtins or mission files")->capture_default_str();
  tgains->add_option("--seeds", gains_seeds, "seeds, as A-B or a comma list (every candidate flies the same ones)")
      ->capture_default_str();
  tgains->add_option("--plant", tgo.plant, "linear (the model in --params) or ardrone")->capture_default_str();
  tgains->add_option("--algorithm", tgo.algorithm, "NLopt derivative-free algorithm (LN_* local, GN_* global)")->capture_default_str();
  tgains->add_option("--max-evals", tgo.max_evaluations, "largest number of candidates")->capture_default_str();
  tgains->add_option("--duration", tgo.duration_s, "s flown per mission and seed")->capture_default_str();
  tgains->add_option("--model-error", gains_model_error,
                     "K,DELAY: each seed after the first flies a drone off the model, every K by +-K (relative) and every delay by +-DELAY s")
      ->expected(2)
      ->delimiter(',')
      ->capture_default_str();
  tgains->add_flag("--exact-model", gains_exact_model, "every flight flies the model itself (no model error)");
  add_flight_mode(tgains, gains_delay_comp, gains_no_cancel);
  tgains->callback([&] {
    tgo.model_error_k = gains_exact_model ? 0.0 : gains_model_error[0];
    tgo.model_error_delay_s = gains_exact_model ? 0.0 : gains_model_error[1];
    tgo.delay_compensation = flight::parse_delay_compensation(gains_delay_comp);
    tgo.cancel_disturbance = !gains_no_cancel;
    tgo.missions.clear();
    std::stringstream ms(gains_missions);
    for (std::string m; std::getline(ms, m, ',');)
      if (!m.empty()) tgo.missions.push_back(m);
    tgo.seeds = parse_seeds(gains_seeds);
    tgo.validate();
    Params p = read_all_params(gains_params);
    const InputRecord input = hashed_input(gains_params);  // hashed as read, before the minutes of tuning
    ensure_parent_dir(gains_out);
    static std::atomic<bool> stop{false};
    tgo.stop = &stop;
    std::signal(SIGINT, [](int) { stop = true; });
    if (tgo.model_error_on())
      for (const std::string& d : tuning::tuning_drones(p, tgo)) std::cerr << "tune gains: flies " << d << "\n";
    const auto r = tuning::tune_gains(p, tgo, [](const tuning::GainTuningProgress& pr) {
      std::cerr << "\rtune gains: " << pr.evaluations << "/" << pr.max_evaluations << " candidates, best " << fmt(pr.best, 5)
                << ", " << fmt(pr.elapsed_s, 0) << " s elapsed, about " << fmt(pr.remaining_s, 0) << " s left   " << std::flush;
    });
    std::signal(SIGINT, SIG_DFL);
    std::cerr << "\n";
    p.controller = r.tuned;
    p.meta = new_meta(cmdline, {input});
    p.meta.figures = tuning::meta_figures(r, tgo);
    for (std::size_t a = 0; a < 4; ++a) {
      if (r.tuned_axis[a]) continue;
      const std::string kept = std::string(tuning::kGainAxisNames[a]) + ": no mission moves its reference or pushes along it, so its gains are kept (kp " +
                               fmt(r.tuned.kp(static_cast<int>(a)), 2) + ", kd " + fmt(r.tuned.kd(static_cast<int>(a)), 2) +
                               "); add a mission that does to tune them";
      std::cerr << "tune gains: warning: " << kept << "\n";
      p.meta.warnings.push_back(kept);
    }
    for (const auto& b : r.on_bounds) {
      std::cerr << "tune gains: warning: " << b << "\n";
      p.meta.warnings.push_back(b);
    }
    write_params(gains_out, p);
    std::cout << (r.stopped ? "stopped; best so far: " : "") << "cost " << fmt(r.cost_before, 5) << " -> " << fmt(r.cost_after, 5)
              << " (mean flight cost " << fmt(r.absolute_before, 5) << " -> " << fmt(r.absolute_after, 5) << ") in " << r.evaluations << " candidates (" << tgo.algorithm << "); kp " << fmt(r.tuned.kp(0), 2) << ", "
              << fmt(r.tuned.kp(1), 2) << ", " << fmt(r.tuned.kp(2), 2) << ", " << fmt(r.tuned.kp(3), 2) << "; kd "
              << fmt(r.tuned.kd(0), 2) << ", " << fmt(r.tuned.kd(1), 2) << ", " << fmt(r.tuned.kd(2), 2) << ", "
              << fmt(r.tuned.kd(3), 2) << "; wrote " << gains_out << "\n";
  });
  add_robustness();
}

void TuneCommands::add_robustness() {
  trobust = tune->add_subcommand("robustness", "Fly the gains of a parameter file on a drone off its model: every corner of K and delays");
  trobust->add_option("--params", robust_params, "parameter file (model and controller sections)")->required();
  trobust->add_option("--mission", tro.mission, "builtin or mission file")->capture_default_str();
  trobust->add_option("--seed", tro.seed, "seed of the flights' noise (the same for every corner)")->capture_default_str();
  trobust->add_option("--plant", tro.plant, "linear (the model in --params) or ardrone")->capture_default_str();
  trobust->add_option("--model-error", robust_model_error, "K,DELAY: the corners, every K at 1 +- K and every delay +- DELAY s")
      ->expected(2)
      ->delimiter(',')
      ->capture_default_str();
  trobust->add_option("--duration", tro.duration_s, "s flown per corner")->capture_default_str();
  trobust->add_option("--stable-rmse", tro.stable_rmse_m, "m: a flight whose x, y or z RMSE reaches this is unstable")->capture_default_str();
  trobust->add_option("--out", robust_out, "CSV to write (atomically): every corner's factors and RMSE");
  add_flight_mode(trobust, robust_delay_comp, robust_no_cancel);
  trobust->callback([&] {
    tro.k_error = robust_model_error[0];
    tro.delay_s = robust_model_error[1];
    tro.delay_compensation = flight::parse_delay_compensation(robust_delay_comp);
    tro.cancel_disturbance = !robust_no_cancel;
    tro.validate();
    const Params p = read_all_params(robust_params);
    if (!robust_out.empty()) ensure_parent_dir(robust_out);
    const tuning::RobustnessResult r = tuning::robustness(p, tro);
    auto row = [](const std::string& name, const tuning::RobustnessFlight& f) {
      std::cout << name << "  x " << fmt(f.rmse(0), 4) << "  y " << fmt(f.rmse(1), 4) << "  z " << fmt(f.rmse(2), 4) << " m  yaw "
                << fmt(f.rmse(3), 4) << " rad" << (f.stable() ? "" : "  UNSTABLE: " + f.why) << "\n";
    };
    std::cout << tro.mission << ", seed " << tro.seed << ", " << tro.plant << " plant, " << fmt(tro.duration_s, 0)
              << " s: RMSE reference - truth after " << fmt(tro.settle_s, 0) << " s\n";
    row("nominal      ", r.nominal);
    const tuning::RobustnessFlight& w = r.corners[r.worst];
    row("worst corner ", w);
    std::cout << "worst corner is " << w.error.describe() << "\n";
    std::cout << "what each error costs (mean x+y+z RMSE with it high minus low):";
    for (std::size_t b = 0; b < r.effect.size(); ++b)
      std::cout << (b < 8 ? " K" + std::to_string(b + 1) : std::string(" delay")) << " " << (r.effect[b] >= 0 ? "+" : "") << fmt(r.effect[b], 4);
    std::cout << " m\n";
    if (!robust_out.empty()) write_file_atomic(robust_out, tuning::robustness_csv(r));
    std::cout << "largest over the 512 corners, against nominal: x " << fmt(r.worst_ratio(0), 2) << "x  y " << fmt(r.worst_ratio(1), 2)
              << "x  z " << fmt(r.worst_ratio(2), 2) << "x  yaw " << fmt(r.worst_ratio(3), 2) << "x; worst x+y+z "
              << fmt(w.rmse_xyz() / std::max(1e-12, r.nominal.rmse_xyz()), 2) << "x\n";
    const std::string stable = "stable at " + std::to_string(r.corners.size() - r.unstable) + " of " + std::to_string(r.corners.size()) +
                               " corners" + (r.nominal.stable() ? "" : ", unstable on the model itself");
    if (r.unstable > 0 || !r.nominal.stable()) throw CommandExit{kExitUnstable, stable};
    std::cout << stable << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_tune_commands(CLI::App& app, const std::string& cmdline) { return make_group<TuneCommands>(app, cmdline); }

}  // namespace colibri::apps
