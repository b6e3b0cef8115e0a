// Simulator speed: plant plus sensors per step (target >= 1,000,000 steps/s on one core) and one
// rendered 640x360 frame (target <= 2 ms).
#include <benchmark/benchmark.h>

#include "colibri/sim/camera.hpp"
#include "colibri/sim/simulator.hpp"

namespace {

using namespace colibri;

void plant_and_sensors(benchmark::State& state, sim::PlantKind kind) {
  const Params p = sim::with_default_sim(default_params());
  sim::SimOptions o;
  o.plant = kind;
  o.seed = 1;
  sim::Simulator s(p, o);
  TruthState s0;
  s0.s(kZ) = 1.2;
  s.reset(s0);
  Vec4 u(0.1, -0.1, 0.05, 0.02);
  std::int64_t n = 0;
  for (auto _ : state) {
    const auto out = s.step(u);
    benchmark::DoNotOptimize(out.nav);
    // A varying command so that nothing is constant-folded; about 1.5 s period at 200 Hz.
    if ((++n & 127) == 0) u = -u;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_ArdronePlantAndSensors(benchmark::State& state) { plant_and_sensors(state, sim::PlantKind::kArdrone); }
void BM_LinearPlantAndSensors(benchmark::State& state) { plant_and_sensors(state, sim::PlantKind::kLinear); }
BENCHMARK(BM_ArdronePlantAndSensors);
BENCHMARK(BM_LinearPlantAndSensors);

void BM_RenderFrame(benchmark::State& state) {
  const Params p = sim::with_default_sim(default_params());
  sim::MarkRenderer r(*p.camera, *p.marker, sim::default_sim_params().camera, 7);
  TruthState t;
  t.s << 0.3, 0.1, 1.2, 0.05, 0, 0, 0, 0;
  t.roll = 0.03;
  cv::Mat img;
  for (auto _ : state) {
    const auto v = r.render_into(t, img);
    benchmark::DoNotOptimize(v.count);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);

}  // namespace
