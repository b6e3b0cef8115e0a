// Gain tuning in closed-loop simulation (gain_tuning.hpp).
#include "colibri/tuning/gain_tuning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "colibri/core/error.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/plant.hpp"
#include "nlopt_search.hpp"

namespace colibri::tuning {

void GainTuningOptions::validate() const {
  if (missions.empty()) throw InputError("tune gains: --missions is empty");
  if (seeds.empty()) throw InputError("tune gains: --seeds is empty");
  sim::parse_plant(plant);
  derivative_free_algorithm(algorithm);
  if (max_evaluations < 1) throw InputError("tune gains: --max-evals must be >= 1");
  if (restarts < 0) throw InputError("tune gains: restarts must be >= 0");
  if (!(duration_s > settle_s) || !(settle_s >= 0)) throw InputError("tune gains: the flights must last longer than the settling time");
}

namespace {

struct Job {
  const missions::Mission* mission;
  std::uint64_t seed;
};

// One flight's cost terms.
double flight_cost(const Params& p, const Job& j, const GainTuningOptions& o) {
  flight::SimulateOptions so;
  so.plant = o.plant;
  so.seed = j.seed;
  so.render = false;
  flight::FlightOptions fo;
  fo.duration_s = o.duration_s;
  fo.score_after_s = o.settle_s;
  const flight::FlightSummary s = flight::simulate_mission(p, *j.mission, so, fo, nullptr);
  if (s.scored_cycles == 0) return 1e3;
  const Vec4& r = s.tracking_rmse;
  const Vec4& mx = s.tracking_max;
  const double c = r(0) + r(1) + r(2) + o.w_yaw * r(3) + o.w_max * (mx(0) + mx(1) + mx(2) + o.w_yaw * mx(3)) +
                   o.w_saturation * static_cast<double>(s.scored_saturated) / static_cast<double>(s.scored_cycles);
  return std::isfinite(c) ? std::min(c, 1e3) : 1e3;
}

double mean_cost(const Params& p, const std::vector<Job>& jobs, const GainTuningOptions& o) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t n = std::min<std::size_t>(jobs.size(), o.threads > 0 ? static_cast<std::size_t>(o.threads) : hw);
  std::vector<double> cost(jobs.size(), 0.0);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < jobs.size();) cost[i] = flight_cost(p, jobs[i], o);
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < n; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  double sum = 0.0;
  for (double c : cost) sum += c;
  return sum / static_cast<double>(jobs.size());
}

struct Flights {
  std::vector<std::unique_ptr<missions::Mission>> missions;
  std::vector<Job> jobs;
};

Flights make_flights(const Params& p, const GainTuningOptions& o) {
  Flights f;
  for (const auto& name : o.missions) f.missions.push_back(missions::load(name));
  for (const auto& m : f.missions) {
    // A mission that pins the commands at their limits from its start cannot be tuned for.
    flight::SimulateOptions so;
    so.plant = o.plant;
    so.seed = o.seeds.front();
    so.render = false;
    flight::FlightOptions fo;
    fo.duration_s = 1.0;
    fo.score_after_s = 0.0;
    const auto s = flight::simulate_mission(p, *m, so, fo, nullptr);
    if (s.scored_cycles && s.scored_saturated > 0.9 * static_cast<double>(s.scored_cycles))
      throw InputError("mission " + m->name() + " saturates the drone from its first second (" +
                       std::to_string(100 * s.scored_saturated / s.scored_cycles) +
                       " % of the cycles at a command limit): slow it down or start it where the drone is");
    for (std::uint64_t seed : o.seeds) f.jobs.push_back({m.get(), seed});
  }
  return f;
}

ControllerParams gains_from(const ControllerParams& base, const std::vector<double>& x) {
  ControllerParams c = base;
  for (int i = 0; i < 4; ++i) {
    c.kp(i) = std::exp(x[static_cast<std::size_t>(i)]);
    c.kd(i) = std::exp(x[static_cast<std::size_t>(4 + i)]);
  }
  return c;
}

}  // namespace

double tracking_cost(const Params& p, const GainTuningOptions& o) {
  o.validate();
  const Flights f = make_flights(p, o);
  return mean_cost(p, f.jobs, o);
}

GainTuningResult tune_gains(const Params& p, const GainTuningOptions& o, const std::function<void(const GainTuningProgress&)>& progress) {
  o.validate();
  const ControllerParams& start = require_section(p.controller, p, "controller", "tune gains");
  require_section(p.model, p, "model", "tune gains");
  const Flights flights = make_flights(p, o);
  std::vector<double> x(8), lo(8), hi(8);
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    lo[k] = std::log(kKpMin), hi[k] = std::log(kKpMax);
    lo[k + 4] = std::log(kKdMin), hi[k + 4] = std::log(kKdMax);
    x[k] = std::clamp(std::log(start.kp(i)), lo[k], hi[k]);
    x[k + 4] = std::clamp(std::log(start.kd(i)), lo[k + 4], hi[k + 4]);
  }
  GainTuningResult res;
  Params q = p;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> best_x = x;
  double best = 1e300;
  nlopt::opt* current = nullptr;
  auto eval = [&](const std::vector<double>& v) {
    if (o.stop && o.stop->load()) {
      res.stopped = true;
      if (current) current->force_stop();
      return best;
    }
    q.controller = gains_from(start, v);
    const double c = mean_cost(q, flights.jobs, o);
    ++res.evaluations;
    if (c < best) best = c, best_x = v;
    if (progress) {
      GainTuningProgress pr;
      pr.evaluations = res.evaluations;
      pr.max_evaluations = o.max_evaluations;
      pr.best = best;
      pr.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      pr.remaining_s = pr.elapsed_s / res.evaluations * (o.max_evaluations - res.evaluations);
      progress(pr);
    }
    return c;
  };
  res.cost_before = eval(x);
  const nlopt::algorithm alg = derivative_free_algorithm(o.algorithm);
  const bool global = o.algorithm[0] == 'G';
  for (int round = 0; round <= (global ? 0 : o.restarts) && res.evaluations < o.max_evaluations && !res.stopped; ++round) {
    nlopt::opt opt(alg, 8);
    current = &opt;
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_maxeval(o.max_evaluations - res.evaluations);
    opt.set_xtol_rel(1e-3);
    std::vector<double> xr = best_x;
    minimize(opt, xr, eval);
    current = nullptr;
  }
  res.tuned = gains_from(start, best_x);
  res.cost_after = best;
  return res;
}

}  // namespace colibri::tuning
