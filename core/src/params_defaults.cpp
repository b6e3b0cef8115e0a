// The default parameter file (params.hpp).
#include <numbers>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"

namespace colibri {

Params default_params() {
  Params p;
  ModelParams m;
  // The paper's group's simulation constants (../paper NOTES: 4.72, 0.28, 6.23, 0.53, 2.65, 2.58,
  // 2.38, 1.52): a nominal plant and a starting guess for identification.
  m.K << 4.72, 0.28, 6.23, 0.53, 2.65, 2.58, 2.38, 1.52;
  m.delay_s.setZero();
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
  auto& a = s.ardrone;
  a.euler_angle_max = 12.0 * std::numbers::pi / 180.0;
  a.control_vz_max = 0.7;
  a.control_yaw = 100.0 * std::numbers::pi / 180.0;
  a.attitude_frequency = 7.0;
  a.attitude_damping = 0.7;
  a.drag_linear = 0.25;
  a.drag_quadratic = 0.12;
  a.vz_time_constant = 0.35;
  a.yaw_rate_time_constant = 0.5;
  a.command_delay = 0.06;
  a.altitude_max = 3.0;
  a.hover_velocity_gain = 2.5;
  a.hover_position_gain = 1.5;
  a.hover_fix_speed = 0.05;
  auto& n = s.navdata;
  n.rate = 200.0;
  n.altitude_noise = 0.01;
  n.altitude_outlier_probability = 0.002;
  n.altitude_outlier_size = 0.3;
  n.velocity_noise = 0.05;
  n.velocity_bias = 0.007;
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
