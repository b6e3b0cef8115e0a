// Flight-runtime costs per call: one filter cycle (predict + navdata update), a late fix fused
// with its replay, one controller evaluation with delay compensation, one marker vision pass on a
// rendered 640x360 image, and a whole geometric-fix closed-loop step (what tuning pays per step).
#include <benchmark/benchmark.h>

#include <memory>
#include <optional>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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

// The filter with none of the states beyond eq. (5) (0), every one (1), or the disturbances alone
// (2: what the controller cancels; docs/math.md).
FilterParams filter_params(std::int64_t extra_states) {
  FilterParams f = *default_params().filter;
  if (extra_states != 0) {
    f.disturbance_xy = 0.1;
    f.disturbance_z = 0.1;
  }
  if (extra_states == 1) {
    f.velocity_bias = 0.01;
    f.altitude_offset = 0.005;
    f.heading_offset = 0.1;
  }
  return f;
}

void BM_FilterNavdataCycle(benchmark::State& state) {
  const Params p = sim::with_default_sim(default_params());
  estimation::FilterOptions o;
  o.model_prediction = state.range(0) != 0;
  estimation::KalmanFilter kf(filter_params(state.range(1)), o, *p.model);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.1));
  int k = 0;
  for (auto _ : state) {
    kf.add_navdata(nav_at(++k), Vec4(0.1, 0.0, 0.0, 0.0));
    benchmark::DoNotOptimize(kf.state().x.data());
  }
}
BENCHMARK(BM_FilterNavdataCycle)->ArgsProduct({{0, 1}, {0, 1, 2}})->ArgNames({"model", "states"});

void BM_FilterLateFix100ms(benchmark::State& state) {
  estimation::KalmanFilter kf(filter_params(state.range(0)), estimation::FilterOptions{}, std::nullopt);
  kf.reset(0.0, Vec8::Zero(), Vec8::Constant(0.1));
  int k = 0;
  for (int i = 0; i < 200; ++i) kf.add_navdata(nav_at(++k));
  for (auto _ : state) {
    kf.add_navdata(nav_at(++k));
    // a fix captured 20 samples (100 ms) ago, where the drone was then: 20 navdata updates replayed
    const Vec8 x = kf.state().eq5();
    benchmark::DoNotOptimize(kf.add_fix({0.005 * (k - 20), x(kX) - 0.1 * x(kXDot), x(kY) - 0.1 * x(kYDot)}));
  }
  state.counters["rejected"] = static_cast<double>(kf.stats().fixes_rejected);
}
BENCHMARK(BM_FilterLateFix100ms)->Arg(0)->Arg(1)->Arg(2)->ArgName("states");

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

// One rendered 640x360 image of the mark, from 1.2 m off its axis at 2.2 m, rolled 0.1 rad.
struct MarkFrame {
  Params p = sim::with_default_sim(default_params());
  cv::Mat img;
  MarkFrame() {
    sim::MarkRenderer r(*p.camera, *p.marker, sim::default_sim_params().camera, 3);
    TruthState s;
    s.s << 0.3, -0.2, 1.1, 0.1, 0, 0, 0, 0;
    s.roll = 0.1;
    img = r.render(0.0, s).bgr;
  }
};

// The marker vision, state.range(0): 0 the whole image, 1 tracking (the window predict_window
// gives from the true pose, as the runtime's estimate would).
void BM_LocateMark(benchmark::State& state) {
  const MarkFrame f;
  std::optional<cv::Rect> window;
  if (state.range(0)) window = vision::predict_window(*f.p.camera, *f.p.marker, Vec3(0.3, -0.2, 1.1), 0.1, 0.0, 0.1);
  (void)vision::locate_mark(f.img, 0.1, 0.0, 0.1, *f.p.camera, *f.p.marker);  // the colour table, built once
  for (auto _ : state) {
    const auto o = vision::locate_mark(f.img, 0.1, 0.0, 0.1, *f.p.camera, *f.p.marker, {}, window);
    if (!o.ok || o.window.has_value() != window.has_value()) state.SkipWithError(o.ok ? "not in the window" : o.reason.c_str());
    benchmark::DoNotOptimize(o.p_w_b.data());
  }
}
BENCHMARK(BM_LocateMark)->ArgName("tracking")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// OpenCV's bare pipeline on the same image, the yardstick: HSV conversion, inRange, BBDT
// connected components and one IPPE solvePnP of the four blobs in the right order.
void BM_BareOpenCVPipeline(benchmark::State& state) {
  const MarkFrame f;
  const auto& mk = *f.p.marker;
  const auto& c = *f.p.camera;
  const auto first = vision::locate_mark(f.img, 0.1, 0.0, 0.1, c, mk);
  if (!first.ok) {
    state.SkipWithError(first.reason.c_str());
    return;
  }
  std::vector<cv::Point3d> object;
  for (const Vec3& q : mk.points_m) object.emplace_back(q(0), q(1), q(2));
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Mat dist(c.distortion, true);
  cv::Mat hsv, mask, labels, stats, centroids, rvec, tvec;
  for (auto _ : state) {
    cv::cvtColor(f.img, hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(mk.hsv_low(0), mk.hsv_low(1), mk.hsv_low(2)), cv::Scalar(mk.hsv_high(0), mk.hsv_high(1), mk.hsv_high(2)), mask);
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S, cv::CCL_BBDT);
    std::vector<cv::Point2d> image;
    for (const int b : first.blob_of_point) image.emplace_back(first.blobs[static_cast<std::size_t>(b)].centre_px(0), first.blobs[static_cast<std::size_t>(b)].centre_px(1));
    cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE);
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(tvec.data);
  }
}
BENCHMARK(BM_BareOpenCVPipeline)->Unit(benchmark::kMillisecond);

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
