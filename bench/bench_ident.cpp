// Identification speed: a 10-minute 200 Hz log (120,000 samples, all four axes, delay search
// included) fitted on one core (target <= 1 s), by output error and with z and yaw by prediction
// error (--disturbance).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "colibri/ident/identify.hpp"
#include "colibri/sim/excite.hpp"

namespace {

using namespace colibri;

const FlightLog& ten_minutes() {
  static const FlightLog log = [] {
    Params p = sim::with_default_sim(default_params());
    p.model->delay_s = Vec4(0.10, 0.08, 0.05, 0.12);
    sim::SimOptions o;
    o.plant = sim::PlantKind::kLinear;
    o.seed = 11;
    sim::Simulator s(p, o);
    sim::ExciteOptions eo;
    eo.duration_s = 600.0;
    const auto path = std::filesystem::temp_directory_path() / "colibri_bench_ident.csv";
    LogWriter w(path, sim::excitation_log_groups());
    sim::fly_excitation(s, eo, 11, w);
    w.close();
    return read_log(path);
  }();
  return log;
}

void BM_Identify10MinuteLog(benchmark::State& state) {
  const std::vector<FlightLog> logs{ten_minutes()};  // copied once, outside the timed loop
  ident::IdentOptions o;
  o.disturbance = state.range(0) != 0;
  for (auto _ : state) {
    const auto r = ident::identify(logs, o);
    benchmark::DoNotOptimize(r.model.K.data());
  }
  state.counters["samples"] = static_cast<double>(logs[0].rows.size());
}
// One fit per repetition; the median of five, as one run on a shared virtual core varies by 10 %.
BENCHMARK(BM_Identify10MinuteLog)->ArgName("disturbance")->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
