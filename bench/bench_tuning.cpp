// Gain tuning's wall time: `colibri tune gains` as the CLI runs it by default (circle, eight and
// waypoints x seeds 1-4 x 60 s at 200 Hz, 300 candidates, the linear plant of
// datasets/ardrone_model.yaml, every core). Not pinned to one core: it is a parallel workload.
#include <benchmark/benchmark.h>

#include <string>

#include "colibri/core/params.hpp"
#include "colibri/tuning/gain_tuning.hpp"

namespace {

using namespace colibri;

void BM_TuneGainsDefaultRun(benchmark::State& state) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  const tuning::GainTuningOptions o;  // the defaults the CLI uses
  int evaluations = 0;
  for (auto _ : state) evaluations += tuning::tune_gains(p, o).evaluations;
  // 200 Hz cycles flown: per candidate, every mission x seed x duration
  const double steps = static_cast<double>(evaluations) * static_cast<double>(o.missions.size() * o.seeds.size()) *
                       o.duration_s * 200.0;
  state.counters["candidates"] = static_cast<double>(evaluations) / static_cast<double>(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TuneGainsDefaultRun)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
