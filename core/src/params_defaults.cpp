// The default parameter file (params.hpp).
#include <numbers>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"

namespace colibri {

std::optional<ArdronePlantParams> ardrone_preset(const std::string& name) {
  ArdronePlantParams a;
  a.preset = name;
  // The firmware's hover (docs/simulator.md) and the ceiling are the same in both.
  a.altitude_max = 3.0;
  a.hover_velocity_gain = 2.5;
  a.hover_position_gain = 1.5;
  a.hover_fix_speed = 0.05;
  a.attitude_frequency = 7.0;
  a.attitude_damping = 0.7;
  a.command_delay = 0.06;
  if (name == "paper") {
    // The drone the paper's group flew (docs/simulator.md, "Presets"): its K1..K8 within 15 %.
    a.euler_angle_max = 0.50;
    a.lateral_tilt_ratio = 1.32;
    a.drag_linear = 0.12;
    a.drag_quadratic = 0.08;
    a.lateral_drag_ratio = 1.9;
    a.control_vz_max = 0.92;
    a.vz_time_constant = 0.25;
    a.vertical_delay = 0.12;
    a.control_yaw = 1.45;
    a.yaw_rate_time_constant = 0.52;
    return a;
  }
  if (name == "indoor") {
    // The firmware's indoor limits (12 deg, 0.7 m/s, 100 deg/s) on a symmetric drone.
    a.euler_angle_max = 12.0 * std::numbers::pi / 180.0;
    a.control_vz_max = 0.7;
    a.control_yaw = 100.0 * std::numbers::pi / 180.0;
    a.drag_linear = 0.25;
    a.drag_quadratic = 0.12;
    a.vz_time_constant = 0.35;
    a.yaw_rate_time_constant = 0.5;
    return a;
  }
  return std::nullopt;
}

ModelParams paper_model() {
  ModelParams m;
  m.K << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  m.delay_s.setZero();
  return m;
}

Params default_params() {
  Params p;
  // The default drone (the `paper` preset) as identification finds it: datasets/make.sh writes
  // these into datasets/ardrone_model.yaml, and a test holds the two equal.
  ModelParams m;
  m.K << 4.9271885961953705, 0.28624378424491026, 6.742479186799573, 0.543199725236381,
      2.6181576288861756, 2.5197307397474593, 2.6614966313324047, 1.51623224604378;
  m.delay_s << 0.27999999999999403, 0.27999999999999403, 0.12499999999999734, 0.04499999999999904;
  ModelGains<double> sigma;
  sigma << 0.006345263272562325, 0.0035754126157271316, 0.007659099000172811, 0.003283786655962582,
      0.019574223381060282, 0.02387759384281048, 0.007891403730682006, 0.010372543831732176;
  m.sigma_K = sigma;
  p.model = m;

  FilterParams f;
  f.process_accel << 1.0, 1.0, 0.5, 0.5;
  // Navdata velocities carry a slowly wandering bias (0.35-0.6 m of dead-reckoning drift a minute
  // on real flights) that the constant-velocity model (6) does not hold: 0.03 m/sqrt(s) lets the
  // position's uncertainty grow about as fast as that drift between fixes.
  f.position_walk = 0.03;
  // Navdata yaw drifts about 0.04 rad a minute on real flights (docs/simulator.md): 0.005 rad/sqrt(s).
  f.yaw_bias_walk = 0.005;
  // The mark's own heading, from IPPE on a 30 cm mark at 2-3.5 m: within about 0.08 rad.
  f.meas_vis_yaw = 0.05;
  f.meas_z = 0.02;
  f.meas_yaw = 0.01;
  f.meas_vx = 0.05;
  f.meas_vy = 0.05;
  f.meas_vis_x = 0.03;
  f.meas_vis_y = 0.03;
  p.filter = f;

  ControllerParams c;
  // Set by hand on the ardrone plant with its identified model (docs/runtime.md): horizontal
  // natural frequency 2 rad/s at damping 0.875, conservative against the 0.28 s horizontal lag;
  // z and yaw 1.7 and 2 rad/s. The untuned defaults gain tuning is measured against.
  c.kp << 4.0, 4.0, 3.0, 4.0;
  c.kd << 3.5, 3.5, 3.0, 3.5;
  c.u_max.setOnes();
  p.controller = c;

  // ardrone_autonomy's sample front-camera calibration of an AR.Drone 2.0 (640x360, plumb_bob).
  CameraParams cam;
  cam.width = 640;
  cam.height = 360;
  cam.fx = 569.883158064802;
  cam.fy = 568.007065238522;
  cam.cx = 331.403348466206;
  cam.cy = 135.879365106014;
  cam.distortion = {-0.526629354780687, 0.274357114262035, 0.0211426202132638, -0.0063942451330052, 0.0};
  cam.t_b_c = Vec3(0.10, 0.0, 0.0);
  cam.mount_rpy.setZero();
  p.camera = cam;

  // Default mark: an asymmetric trapezoid, 30 cm across (docs/marker.md, docs/marker.svg).
  MarkerParams mk;
  mk.points_m = {Vec3(-0.15, -0.10, 0.0), Vec3(0.15, -0.10, 0.0), Vec3(0.05, 0.10, 0.0),
                 Vec3(-0.15, 0.10, 0.0)};
  mk.blob_radius = 0.03;
  mk.hsv_low = Vec3(3, 100, 80);
  mk.hsv_high = Vec3(25, 255, 255);
  mk.min_blob_area = 15.0;
  mk.position_w = Vec3(2.5, 0.0, 1.2);
  mk.yaw_w = std::numbers::pi;  // faces -x_w, towards the origin
  p.marker = mk;

  SimParams s;
  s.step = 0.005;
  s.ardrone = *ardrone_preset("paper");
  auto& n = s.navdata;
  n.rate = 200.0;
  n.altitude_noise = 0.006;
  n.altitude_noise_tilt = 0.03;
  n.altitude_offset = 0.004;
  n.altitude_offset_time = 10.0;
  n.altitude_outlier_probability = 0.002;
  n.altitude_outlier_size = 0.3;
  n.velocity_noise = 0.05;
  n.velocity_bias = 0.009;
  n.velocity_bias_time = 60.0;
  n.yaw_noise = 0.003;
  n.yaw_drift = 6e-4;
  n.yaw_drift_time = 120.0;
  n.attitude_noise = 0.003;
  n.loss_probability = 0.005;
  n.burst_rate = 0.0;
  n.burst_duration = 5.0;
  n.burst_packet_rate = 5.0;
  s.wind.mean_w.setZero();
  s.wind.gust_std = 0.2;
  s.wind.gust_time = 2.0;
  auto& d = s.disturbance;
  d.height_slow = 0.02;
  d.height_slow_time = 4.0;
  d.height_fast = 0.04;
  d.height_fast_time = 0.3;
  d.heading = 0.075;
  d.heading_time = 0.6;
  auto& cs = s.camera;
  cs.rate = 30.0;
  cs.latency = 0.1;
  cs.max_range = 3.5;
  cs.fix_noise = 0.01;
  cs.blur_sigma = 0.8;
  cs.pixel_noise = 3.0;
  cs.illumination_std = 0.1;
  p.sim = s;

  p.meta.schema = kParamsSchema;
  p.meta.command = "colibri params defaults";
  return p;
}

}  // namespace colibri
