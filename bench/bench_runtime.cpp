// Flight-runtime costs per call: one filter cycle (predict + navdata update), a late fix fused
// with its replay, one controller evaluation with delay compensation, one marker vision pass on a
// rendered 640x360 image, and a whole geometric-fix closed-loop step (what tuning pays per step).
#include <benchmark/benchmark.h>

#include <memory>

#include "colibri/control/controller.hpp"
#include "colibri/estimation/filter.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/simflight/simulate.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/sim/camera.hpp"
#include "colibri/sim/random.hpp"
#include "colibri/vision/marker.hpp"

namespace {

using namespace colibri;

NavSample nav_at(int k) {
  NavSample n;
  n.t = 0.005 * k;
  n.vx_b = 0.3 + 0.001 * (k % 7);
  n.z = 1.2;
  n.yaw = 0.1;
  return n;
}

void BM_FilterNavdataCycle(benchmark::State& state) {
  const Params p = sim::with_default_sim(default_params());
  estimation::FilterOptions o;
  o.model_prediction = state.range(0) != 0;
  estimation::KalmanFilter kf(*p.filter, o, *p.model);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.1));
  int k = 0;
  for (auto _ : state) {
    kf.add_navdata(nav_at(++k), Vec4(0.1, 0.0, 0.0, 0.0));
    benchmark::DoNotOptimize(kf.state().x.data());
  }
}
BENCHMARK(BM_FilterNavdataCycle)->Arg(0)->Arg(1)->ArgName("model");

void BM_FilterLateFix100ms(benchmark::State& state) {
  const Params p = sim::with_default_sim(default_params());
  estimation::KalmanFilter kf(*p.filter, estimation::FilterOptions{}, std::nullopt);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.1));
  int k = 0;
  for (int i = 0; i < 200; ++i) kf.add_navdata(nav_at(++k));
  for (auto _ : state) {
    kf.add_navdata(nav_at(++k));
    // a fix captured 20 samples (100 ms) ago: 20 navdata updates replayed
    benchmark::DoNotOptimize(kf.add_fix({0.005 * (k - 20), kf.state().x(kX), kf.state().x(kY)}));
  }
}
BENCHMARK(BM_FilterLateFix100ms);

void BM_ControllerWithDelayCompensation(benchmark::State& state) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  const auto m = missions::builtin("eight");
  CommandHistory h;
  for (int i = 0; i < 100; ++i) h.push(-0.5 + 0.005 * i, Vec4(0.1, -0.1, 0.0, 0.05));
  Vec8 x = Vec8::Zero();
  x(kZ) = 1.2;
  const control::DelayPredictor predictor(*p.model, 0.01);  // as the runtime has it: made once a flight
  for (auto _ : state) {
    const double hz = std::max(p.model->delay_s(0), p.model->delay_s(1));
    const Vec8 xp = predictor.ahead(x, 0.0, hz, h);
    benchmark::DoNotOptimize(control::inverse_dynamics(xp, m->at(hz), *p.controller, p.model->K).u.data());
  }
}
BENCHMARK(BM_ControllerWithDelayCompensation);

void BM_LocateMark(benchmark::State& state) {
  const Params p = sim::with_default_sim(default_params());
  sim::MarkRenderer r(*p.camera, *p.marker, sim::default_sim_params().camera, 3);
  TruthState s;
  s.s << 0.3, -0.2, 1.1, 0.1, 0, 0, 0, 0;
  s.roll = 0.1;
  const cv::Mat img = r.render(0.0, s).bgr;
  for (auto _ : state) {
    const auto o = vision::locate_mark(img, 0.1, 0.0, 0.1, *p.camera, *p.marker);
    if (!o.ok) state.SkipWithError(o.reason.c_str());
    benchmark::DoNotOptimize(o.p_w_b.data());
  }
}
BENCHMARK(BM_LocateMark)->Unit(benchmark::kMillisecond);

// A 60 s geometric-fix circle through the whole loop, per simulated step; with `replay`, the
// simulator's draws come from a recording of the same seed, as gain tuning's candidates fly them
// (sim/random.hpp's NoiseRecording).
void BM_ClosedLoopGeometric60s(benchmark::State& state) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  const auto m = missions::builtin("circle");
  simflight::SimulateOptions so;
  so.render = false;
  flight::FlightOptions o;
  o.duration_s = 60.0;
  if (state.range(0)) {
    so.record_noise = std::make_shared<sim::NoiseRecording>();
    simflight::simulate_mission(p, *m, so, o, nullptr);
    so.record_noise->complete = true;
    so.replay_noise = std::move(so.record_noise);
  }
  std::uint64_t cycles = 0;
  for (auto _ : state) cycles += simflight::simulate_mission(p, *m, so, o, nullptr).cycles;
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(cycles), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopGeometric60s)->ArgName("replay")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
