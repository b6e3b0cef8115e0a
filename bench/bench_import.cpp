// Imports of other tools' recordings: a 60 s ROS bag of ardrone_autonomy at 200 Hz (written once by
// tests/write_ardrone_bag.py with python3-rosbag; skipped without it).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "colibri/rosbags/bag.hpp"

namespace {

void BM_ImportRosBag60sAt200Hz(benchmark::State& state) {
  const std::filesystem::path bag = std::filesystem::temp_directory_path() / "colibri_bench_60s.bag";
  const std::string cmd = "/usr/bin/python3 " + std::string(COLIBRI_SOURCE_DIR) + "/tests/write_ardrone_bag.py " + bag.string() + " 60 200";
  if (std::system(cmd.c_str()) != 0) {
    state.SkipWithError("no python3-rosbag to write the bag with");
    return;
  }
  std::size_t rows = 0;
  for (auto _ : state) rows = colibri::rosbags::import_bag(bag, {}).log.rows.size();
  state.counters["rows"] = static_cast<double>(rows);
  std::filesystem::remove(bag);
}
BENCHMARK(BM_ImportRosBag60sAt200Hz)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
