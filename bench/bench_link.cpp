// The AR.Drone link's costs: navdata arrival to AT*PCMD sent through the whole runtime (emulator on
// loopback, vision on its own thread; with the live view and a page reading it, or without), and
// H.264 decoding of the drone's 640x360 stream.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "colibri/ardrone/pave.hpp"
#include "colibri/ardrone/video_decoder.hpp"
#include "colibri/core/files.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/view/feed.hpp"
#include "colibri/view/server.hpp"

// After Eigen: <resolv.h>, which cpp-httplib includes, defines _res, a name Eigen uses.
#include <httplib.h>

namespace {

using namespace colibri;

void BM_NavdataToPcmdLatency(benchmark::State& state) {
  const Params p = read_params(std::string(COLIBRI_SOURCE_DIR) + "/datasets/ardrone_model.yaml");
  const auto m = missions::builtin("hover");
  flight::LatencyHistogram lat;
  for (auto _ : state) {
    emulator::EmulatorOptions eo;
    eo.port_base = 30000 + static_cast<int>(::getpid() % 1000) * 3;
    eo.duration_s = 60.0;
    eo.video = state.range(0) != 0;
    std::atomic<bool> stop{false};
    // The drone's own work (physics, rendering, H.264 encoding) costs a real ground station
    // nothing: here it shares the cores, at low priority.
    std::thread emu([&] {
      flight::lower_priority();
      emulator::run_emulator(p, eo, stop);
    });
    {
      flight::ArdroneLinkOptions lo;
      lo.host = "127.0.0.1";
      lo.port_base = eo.port_base;
      lo.video = eo.video;
      flight::ArdroneLink link(lo);
      if (const auto end = link.take_off()) throw std::runtime_error("take-off: " + end->reason);
      flight::FlightOptions fo;
      fo.duration_s = 20.0;
      fo.vision_thread = true;
      // view:1: the live view on, and a page reading its updates and its camera all along.
      view::Feed feed;
      std::optional<view::ViewServer> server;
      std::atomic<bool> done{false};
      std::vector<std::thread> page;
      if (state.range(1) != 0) {
        view::ViewOptions vo;
        vo.port = 0;
        server.emplace(vo, view::ViewInfo{}, feed);
        fo.watch = &feed;
        fo.image_watch = &feed;
        for (const char* path : {"/events", "/camera.mjpg"})
          page.emplace_back([&, path] {
            httplib::Client c("127.0.0.1", server->port());
            c.Get(path, [&](const char*, std::size_t) { return !done.load(); });
          });
      }
      flight::fly(link, *m, p, fo, nullptr);
      done = true;
      for (auto& t : page) t.join();
      link.land();
      lat = link.cycle_latencies();
    }
    stop = true;
    emu.join();
  }
  if (lat.count() == 0) {
    state.SkipWithError("no control cycle");
    return;
  }
  state.counters["cycles"] = static_cast<double>(lat.count());
  state.counters["p50_us"] = 1e6 * lat.quantile(0.5);
  state.counters["p99_us"] = 1e6 * lat.quantile(0.99);
  state.counters["max_us"] = 1e6 * lat.quantile(1.0);
}
BENCHMARK(BM_NavdataToPcmdLatency)
    ->ArgNames({"video", "view"})
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

void BM_DecodeH264Frame640x360(benchmark::State& state) {
  const std::filesystem::path f = std::filesystem::path(COLIBRI_SOURCE_DIR) / "../shared/fixtures/ardrone/video/python-ardrone_tcp5555.capture";
  if (!std::filesystem::exists(f)) {
    state.SkipWithError("the real capture is not in ../shared/fixtures: skipped");
    return;
  }
  const ardrone::PaveSplit s = ardrone::split_pave(read_file_bytes(f));
  std::size_t frames = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    ardrone::H264Decoder dec;  // the stream from its IDR frame each time
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& fr : s.frames) benchmark::DoNotOptimize(dec.decode(fr, 0.0));
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    frames += s.frames.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["ms_per_frame"] = 1e3 * seconds / static_cast<double>(frames);
}
BENCHMARK(BM_DecodeH264Frame640x360)->Unit(benchmark::kMillisecond);

}  // namespace
