// Flight-log reading: a one-hour 200 Hz log (720,000 rows, every group of an excitation flight)
// read with the streaming reader (target < 1 s).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "colibri/core/flight_log.hpp"

namespace {

using namespace colibri;

std::filesystem::path hour_log() {
  static const std::filesystem::path path = [] {
    const auto p = std::filesystem::temp_directory_path() / "colibri_bench_hour.csv";
    LogGroups g;
    g.vis = g.ref = g.gt = g.event = true;
    LogWriter w(p, g);
    LogRow r;
    for (int i = 0; i < 720000; ++i) {
      const double t = i * 0.005;
      r.t = t;
      r.u = Vec4(0.4 * std::sin(t), 0.3 * std::cos(1.3 * t), 0.1 * std::sin(0.7 * t), -0.2);
      r.nav = NavSample{t, 0.2 * std::sin(t), -0.1, 1.2 + 0.01 * std::sin(5 * t), 0.01, -0.02, std::sin(0.1 * t)};
      r.has_vis = i % 7 == 0;
      r.vis = VisualFix{t - 0.1, 0.5 * std::sin(t), 0.25};
      r.has_ref = true;
      r.ref = Vec4(0, 0, 1.2, 0);
      r.has_gt = true;
      r.gt << std::sin(t), std::cos(t), 1.2, 0.1, 0.2, 0.3, 0.0, 0.01;
      r.event = i == 0 ? "start" : "";
      w.write(r);
    }
    w.close();
    return p;
  }();
  return path;
}

void BM_ReadHourLog(benchmark::State& state) {
  const auto p = hour_log();
  std::size_t rows = 0;
  for (auto _ : state) {
    LogReader reader(p);
    LogRow row;
    rows = 0;
    while (reader.next(row)) ++rows;
    benchmark::DoNotOptimize(rows);
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(p)) / 1e6;
}
BENCHMARK(BM_ReadHourLog)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_ReadHourLogIntoMemory(benchmark::State& state) {
  const auto p = hour_log();
  for (auto _ : state) {
    const FlightLog log = read_log(p);
    benchmark::DoNotOptimize(log.rows.data());
  }
}
BENCHMARK(BM_ReadHourLogIntoMemory)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
