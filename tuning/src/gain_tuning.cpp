// Gain tuning in closed-loop simulation (gain_tuning.hpp).
#include "colibri/tuning/gain_tuning.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <thread>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/simflight/simulate.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/model_error.hpp"
#include "colibri/sim/plant.hpp"
#include "colibri/sim/random.hpp"
#include "nlopt_search.hpp"

namespace colibri::tuning {

namespace {

// --model-error's K and delay spans, for `who`.
void check_model_error(const char* who, double k, double delay_s) {
  if (!(k >= 0.0 && k <= sim::kModelErrorSpanMax))
    throw InputError(std::string(who) + ": --model-error: the K error must be in [0, " + format_double(sim::kModelErrorSpanMax) + "]");
  if (!(delay_s >= 0.0 && delay_s <= 0.5)) throw InputError(std::string(who) + ": --model-error: the delay error must be in [0, 0.5] s");
}

}  // namespace

void GainTuningOptions::validate() const {
  if (missions.empty()) throw InputError("tune gains: --missions is empty");
  if (seeds.empty()) throw InputError("tune gains: --seeds is empty");
  sim::parse_plant(plant);
  derivative_free_algorithm(algorithm);
  if (max_evaluations < 1) throw InputError("tune gains: --max-evals must be >= 1");
  if (restarts < 0) throw InputError("tune gains: restarts must be >= 0");
  if (!(duration_s > settle_s) || !(settle_s >= 0)) throw InputError("tune gains: the flights must last longer than the settling time");
  check_model_error("tune gains", model_error_k, model_error_delay_s);
}

namespace {

struct Job {
  const missions::Mission* mission;
  std::uint64_t seed;
  // The simulator's draws on this job, recorded by its first flight and replayed by the later
  // ones (common random numbers are the same numbers: no need to draw them again). Each job is
  // flown by one thread at a time, and fly_jobs joins its threads before the next candidate.
  std::shared_ptr<sim::NoiseRecording> noise;
  sim::ModelError error;  // the drone flown, against the model the runtime flies
};

// What one flight scored (reference minus truth, after the settling time).
struct FlightTerms {
  Vec4 rmse = Vec4::Zero(), max = Vec4::Zero();
  double saturated = 0.0;  // share of the cycles with a saturated command
  bool ok = false;         // false: nothing scored, or the flight diverged
  std::string ended_early;  // the flight's end_reason when it did not fly the whole mission
};

// A tuning flight's simulator: the chosen plant and seed, geometric fixes (no rendering).
simflight::SimulateOptions tuning_sim(const GainTuningOptions& o, std::uint64_t seed) {
  simflight::SimulateOptions so;
  so.plant = o.plant;
  so.seed = seed;
  so.render = false;
  return so;
}

FlightTerms fly_job(const Params& p, const Job& j, const GainTuningOptions& o) {
  simflight::SimulateOptions so = tuning_sim(o, j.seed);
  so.model_error = j.error;
  if (j.noise && j.noise->complete)
    so.replay_noise = j.noise;
  else
    so.record_noise = j.noise;
  flight::FlightOptions fo;
  fo.duration_s = o.duration_s;
  fo.score_after_s = o.settle_s;
  fo.delay_compensation = o.delay_compensation;
  fo.cancel_disturbance = o.cancel_disturbance;
  const flight::FlightSummary s = simflight::simulate_mission(p, *j.mission, so, fo, nullptr);
  if (so.record_noise) so.record_noise->complete = true;
  FlightTerms t;
  if (s.end_cause != flight::EndCause::kCompleted) t.ended_early = s.end_reason;
  if (s.scored_cycles == 0) return t;
  t.rmse = s.tracking_rmse;
  t.max = s.tracking_max;
  t.saturated = static_cast<double>(s.scored_saturated) / static_cast<double>(s.scored_cycles);
  t.ok = t.rmse.allFinite() && t.max.allFinite();
  return t;
}

constexpr double kFailed = 1e3;  // the cost of a flight that scored nothing or diverged

// sum RMSE(x, y, z) + w_yaw RMSE(yaw) + w_max (the same of the largest errors) + w_saturation share.
double absolute_cost(const FlightTerms& t, const GainTuningOptions& o) {
  if (!t.ok) return kFailed;
  const Vec4 w(1.0, 1.0, 1.0, o.w_yaw);
  return std::min(kFailed, w.dot(t.rmse) + o.w_max * w.dot(t.max) + o.w_saturation * t.saturated);
}

// The same with every axis's RMSE and largest error divided by the starting gains' on that flight,
// normalized to 1 (+ the saturation term) at the start.
double relative_cost(const FlightTerms& t, const FlightTerms& start, const GainTuningOptions& o) {
  if (!t.ok || !start.ok) return kFailed;
  const Vec4 w(1.0, 1.0, 1.0, o.w_yaw);
  const Vec4 r = t.rmse.cwiseQuotient(start.rmse.cwiseMax(1e-9)), m = t.max.cwiseQuotient(start.max.cwiseMax(1e-9));
  return std::min(kFailed, (w.dot(r) + o.w_max * w.dot(m)) / ((1.0 + o.w_max) * w.sum()) + o.w_saturation * t.saturated);
}

// Every flight's cost, the flights spread over the threads.
std::vector<FlightTerms> fly_jobs(const Params& p, const std::vector<Job>& jobs, const GainTuningOptions& o) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t n = std::min<std::size_t>(jobs.size(), o.threads > 0 ? static_cast<std::size_t>(o.threads) : hw);
  std::vector<FlightTerms> terms(jobs.size());
  std::atomic<std::size_t> next{0};
  // A flight's exception (a noise replay's logic_error, say: make_flights has already flown
  // every mission once on this thread) ends every thread's work and is rethrown here, on the
  // caller's thread, instead of terminating the program from a worker.
  std::vector<std::exception_ptr> failed(n);
  auto work = [&](std::size_t thread) {
    try {
      for (std::size_t i; (i = next++) < jobs.size();) terms[i] = fly_job(p, jobs[i], o);
    } catch (...) {
      failed[thread] = std::current_exception();
      next = jobs.size();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < n; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  return terms;
}

// Mean over the flights of their absolute cost, or of their relative cost against start.
double mean_cost(const std::vector<FlightTerms>& t, const GainTuningOptions& o, const std::vector<FlightTerms>* start = nullptr) {
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) sum += start ? relative_cost(t[i], (*start)[i], o) : absolute_cost(t[i], o);
  return sum / static_cast<double>(t.size());
}

struct Flights {
  std::vector<std::unique_ptr<missions::Mission>> missions;
  std::vector<Job> jobs;
};

Flights make_flights(const Params& p, const GainTuningOptions& o) {
  Flights f;
  for (const auto& name : o.missions) f.missions.push_back(missions::load(name));
  const Vec8 span = p.model ? sim::model_error_span(*p.model, o.model_error_k) : Vec8::Constant(o.model_error_k);
  for (const auto& m : f.missions) {
    // A mission that pins the commands at their limits from its start cannot be tuned for.
    const simflight::SimulateOptions so = tuning_sim(o, o.seeds.front());
    flight::FlightOptions fo;
    fo.duration_s = 1.0;
    fo.score_after_s = 0.0;
    fo.delay_compensation = o.delay_compensation;
    fo.cancel_disturbance = o.cancel_disturbance;
    const auto s = simflight::simulate_mission(p, *m, so, fo, nullptr);
    if (s.scored_cycles && s.scored_saturated > 0.9 * static_cast<double>(s.scored_cycles))
      throw InputError("mission " + m->name() + " saturates the drone from its first second (" +
                       std::to_string(100 * s.scored_saturated / s.scored_cycles) +
                       " % of the cycles at a command limit): slow it down or start it where the drone is");
    // The first seed flies the model itself; the others a drone off it, the same for every
    // candidate, and another for each mission (three missions of four seeds: nine corners).
    const auto mission_index = static_cast<std::uint64_t>(&m - f.missions.data());
    for (std::size_t i = 0; i < o.seeds.size(); ++i) {
      const std::uint64_t seed = o.seeds[i];
      const std::uint64_t draw_seed = seed + 0x9e3779b97f4a7c15ull * mission_index;
      f.jobs.push_back({m.get(), seed, std::make_shared<sim::NoiseRecording>(),
                        i > 0 && o.model_error_on() ? sim::model_error_draw(span, o.model_error_delay_s, draw_seed) : sim::ModelError{}});
    }
  }
  return f;
}

// The search's vector holds the log-gains of the tuned axes only: kp of each, then kd of each.
ControllerParams gains_from(const ControllerParams& base, const std::vector<double>& x, const std::vector<int>& axes) {
  ControllerParams c = base;
  const std::size_t n = axes.size();
  for (std::size_t i = 0; i < n; ++i) {
    c.kp(axes[i]) = std::exp(x[i]);
    c.kd(axes[i]) = std::exp(x[n + i]);
  }
  return c;
}

}  // namespace

std::vector<std::string> tuning_drones(const Params& p, const GainTuningOptions& o) {
  o.validate();
  require_section(p.model, p, "model", "tune gains");
  const Flights f = make_flights(p, o);
  std::vector<std::string> out;
  for (const Job& j : f.jobs) out.push_back(j.mission->name() + ", seed " + std::to_string(j.seed) + ": " + j.error.describe());
  return out;
}

std::vector<double> tracking_costs(const Params& p, const GainTuningOptions& o) {
  o.validate();
  const Flights f = make_flights(p, o);
  std::vector<double> c;
  for (const FlightTerms& t : fly_jobs(p, f.jobs, o)) c.push_back(absolute_cost(t, o));
  return c;
}

double tracking_cost(const Params& p, const GainTuningOptions& o) {
  const std::vector<double> c = tracking_costs(p, o);
  double sum = 0.0;
  for (double v : c) sum += v;
  return sum / static_cast<double>(c.size());
}

namespace {

// tuned_axes on missions already loaded.
std::array<bool, 4> excited_axes(const std::vector<std::unique_ptr<missions::Mission>>& ms, double duration_s) {
  std::array<bool, 4> out{};
  for (const auto& m : ms) {
    Vec4 lo = m->at(0.0).x, hi = lo;
    for (double t = 0.0; t <= duration_s; t += 0.05) {
      lo = lo.cwiseMin(m->at(t).x);
      hi = hi.cwiseMax(m->at(t).x);
    }
    for (std::size_t a = 0; a < 4; ++a) out[a] = out[a] || hi(static_cast<int>(a)) - lo(static_cast<int>(a)) > 0.05;
    for (const Push& push : m->pushes())
      for (std::size_t a = 0; a < 3; ++a) out[a] = out[a] || std::abs(push.dv_w(static_cast<int>(a))) > 0.05;
  }
  return out;
}

}  // namespace

std::array<bool, 4> tuned_axes(const std::vector<std::string>& names, double duration_s) {
  std::vector<std::unique_ptr<missions::Mission>> ms;
  for (const auto& name : names) ms.push_back(missions::load(name));
  return excited_axes(ms, duration_s);
}

GainTuningResult tune_gains(const Params& p, const GainTuningOptions& o, const std::function<void(const GainTuningProgress&)>& progress) {
  o.validate();
  const ControllerParams& start = require_section(p.controller, p, "controller", "tune gains");
  require_section(p.model, p, "model", "tune gains");
  const Flights flights = make_flights(p, o);
  GainTuningResult res;
  res.tuned_axis = excited_axes(flights.missions, o.duration_s);
  std::vector<int> axes;
  for (int a = 0; a < 4; ++a)
    if (res.tuned_axis[static_cast<std::size_t>(a)]) axes.push_back(a);
  if (axes.empty()) throw InputError("tune gains: no mission moves a reference or pushes the drone: there is nothing to tune for");
  const std::size_t n = axes.size();
  std::vector<double> x(2 * n), lo(2 * n), hi(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    lo[i] = std::log(kKpMin), hi[i] = std::log(kKpMax);
    lo[n + i] = std::log(kKdMin), hi[n + i] = std::log(kKdMax);
    x[i] = std::clamp(std::log(start.kp(axes[i])), lo[i], hi[i]);
    x[n + i] = std::clamp(std::log(start.kd(axes[i])), lo[n + i], hi[n + i]);
  }
  Params q = p;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> best_x = x;
  double best = 1e300, best_absolute = 0.0;
  std::vector<FlightTerms> start_terms;  // the starting gains' flights, for the relative cost
  nlopt::opt* current = nullptr;
  auto eval = [&](const std::vector<double>& v) {
    if (o.stop && o.stop->load()) {
      res.stopped = true;
      if (current) current->force_stop();
      return best;
    }
    q.controller = gains_from(start, v, axes);
    const std::vector<FlightTerms> t = fly_jobs(q, flights.jobs, o);
    if (start_terms.empty()) start_terms = t;
    const double c = mean_cost(t, o, o.relative ? &start_terms : nullptr);
    ++res.evaluations;
    if (res.evaluations == 1) res.absolute_before = mean_cost(t, o);
    if (c < best) best = c, best_x = v, best_absolute = mean_cost(t, o);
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
    nlopt::opt opt(alg, static_cast<unsigned>(2 * n));
    current = &opt;
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_maxeval(o.max_evaluations - res.evaluations);
    opt.set_xtol_rel(1e-3);
    std::vector<double> xr = best_x;
    minimize(opt, xr, eval);
    current = nullptr;
  }
  // Why a gain stayed on a bound: the cost 10 % inside it, the other gains as tuned. A point
  // inside that is better replaces the tuned one (eval keeps the best): the search stopped short.
  for (std::size_t i = 0; i < 2 * n && !res.stopped; ++i) {
    const double width = hi[i] - lo[i];
    const bool at_lo = best_x[i] <= lo[i] + 0.002 * width, at_hi = best_x[i] >= hi[i] - 0.002 * width;
    if (!at_lo && !at_hi) continue;
    const double at_bound = best, v = std::round(std::exp(best_x[i]) * 1e6) / 1e6;  // exp(log(20)) is not 20
    std::vector<double> inside = best_x;
    inside[i] += at_lo ? std::log(1.1) : -std::log(1.1);
    const double change = 100.0 * (eval(inside) - at_bound) / std::max(1e-12, std::abs(at_bound));
    std::string why = std::string(i < n ? "kp " : "kd ") + kGainAxisNames[axes[i % n]] + " = " + format_double(v) + " (its " +
                      (at_lo ? "lower" : "upper") + " bound): ";
    if (change < 0.0)
      why += "10 % inside it is " + format_fixed(-change, 2) + " % better, and is kept: the search had stopped short";
    else if (change < 0.1)
      why += "the missions barely depend on it (the cost moves " + format_fixed(change, 3) + " % 10 % inside the bound)";
    else
      why += "the cost still falls towards the bound (" + format_fixed(change, 2) + " % worse 10 % inside it): the missions want a gain past it";
    res.on_bounds.push_back(why);
  }
  res.tuned = gains_from(start, best_x, axes);
  res.cost_after = best;
  res.absolute_after = best_absolute;
  return res;
}

void RobustnessOptions::validate() const {
  sim::parse_plant(plant);
  check_model_error("tune robustness", k_error, delay_s);
  if (!(duration_s > settle_s) || !(settle_s >= 0)) throw InputError("tune robustness: the flight must last longer than the settling time");
  if (!(stable_rmse_m > 0.0)) throw InputError("tune robustness: --stable-rmse must be > 0");
}

RobustnessResult robustness(const Params& p, const RobustnessOptions& o) {
  o.validate();
  const ModelParams& model = require_section(p.model, p, "model", "tune robustness");
  require_section(p.controller, p, "controller", "tune robustness");
  const std::unique_ptr<missions::Mission> mission = missions::load(o.mission);
  const Vec8 span = sim::model_error_span(model, o.k_error);
  std::vector<sim::ModelError> errors{sim::ModelError{}};
  for (unsigned c = 0; c < 512; ++c) errors.push_back(sim::model_error_corner(span, o.delay_s, c));
  // Every corner is a job of fly_jobs: the mission on the same seed, another drone each.
  GainTuningOptions go;
  go.plant = o.plant;
  go.duration_s = o.duration_s;
  go.delay_compensation = o.delay_compensation;
  go.cancel_disturbance = o.cancel_disturbance;
  go.settle_s = o.settle_s;
  go.threads = o.threads;
  std::vector<Job> jobs;
  for (const sim::ModelError& e : errors) jobs.push_back({mission.get(), o.seed, nullptr, e});
  const std::vector<FlightTerms> terms = fly_jobs(p, jobs, go);
  std::vector<RobustnessFlight> flights(errors.size());
  for (std::size_t i = 0; i < flights.size(); ++i) {
    RobustnessFlight& f = flights[i];
    f.error = errors[i];
    f.rmse = terms[i].rmse;
    if (!terms[i].ended_early.empty()) f.why = "ended early: " + terms[i].ended_early;
    else if (!terms[i].ok) f.why = "nothing scored";
    else if (f.rmse.head<3>().maxCoeff() >= o.stable_rmse_m) f.why = "an RMSE of " + format_fixed(f.rmse.head<3>().maxCoeff(), 3) + " m";
  }
  RobustnessResult r;
  r.nominal = flights.front();
  r.corners.assign(flights.begin() + 1, flights.end());
  auto worse = [](const RobustnessFlight& a, const RobustnessFlight& b) {  // a worse than b
    if (a.stable() != b.stable()) return !a.stable();
    return a.rmse_xyz() > b.rmse_xyz();
  };
  for (std::size_t i = 0; i < r.corners.size(); ++i) {
    const RobustnessFlight& c = r.corners[i];
    if (!c.stable()) ++r.unstable;
    if (worse(c, r.corners[r.worst])) r.worst = i;
    r.worst_ratio = r.worst_ratio.cwiseMax(c.rmse.cwiseQuotient(r.nominal.rmse.cwiseMax(1e-12)));
    for (std::size_t b = 0; b < r.effect.size(); ++b) r.effect[b] += ((i >> b) & 1u ? 1.0 : -1.0) * c.rmse_xyz() / 256.0;
  }
  return r;
}

std::string robustness_csv(const RobustnessResult& r) {
  std::string out = "corner,k1,k2,k3,k4,k5,k6,k7,k8,delay_s,rmse_x,rmse_y,rmse_z,rmse_yaw,stable,why\n";
  auto field = [&](double v) {
    out += ',';
    out += format_double(v);
  };
  auto row = [&](const std::string& name, const RobustnessFlight& f) {
    out += name;
    for (int i = 0; i < 8; ++i) field(f.error.k_factor(i));
    field(f.error.delay_s);
    for (int i = 0; i < 4; ++i) field(f.rmse(i));
    out += f.stable() ? ",1,\"" : ",0,\"";
    for (char ch : f.why) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);  // RFC 4180 quoting
    out += "\"\n";
  };
  row("nominal", r.nominal);
  for (std::size_t c = 0; c < r.corners.size(); ++c) row(std::to_string(c), r.corners[c]);
  return out;
}

std::vector<std::pair<std::string, double>> meta_figures(const GainTuningResult& r, const GainTuningOptions& o) {
  auto f = tuning_figures(r.evaluations, r.cost_before, r.cost_after);
  f.emplace_back("absolute_cost_before", r.absolute_before);
  f.emplace_back("absolute_cost_after", r.absolute_after);
  for (std::size_t i = 0; i < o.seeds.size(); ++i) f.emplace_back("seed_" + std::to_string(i + 1), static_cast<double>(o.seeds[i]));
  f.emplace_back("model_error_k", o.model_error_k);
  f.emplace_back("model_error_delay_s", o.model_error_delay_s);
  f.emplace_back("model_error_flights", o.model_error_on() ? static_cast<double>(o.missions.size() * (o.seeds.size() - 1)) : 0.0);
  f.emplace_back("bound_kp_min", kKpMin);
  f.emplace_back("bound_kp_max", kKpMax);
  f.emplace_back("bound_kd_min", kKdMin);
  f.emplace_back("bound_kd_max", kKdMax);
  for (std::size_t a = 0; a < 4; ++a) f.emplace_back(std::string("tuned_axis_") + kGainAxisNames[a], r.tuned_axis[a] ? 1.0 : 0.0);
  return f;
}

}  // namespace colibri::tuning
