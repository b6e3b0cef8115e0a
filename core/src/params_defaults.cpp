// The default parameter file (params.hpp).
#include <numbers>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"

namespace colibri {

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

  p.meta.schema = kParamsSchema;
  p.meta.command = "colibri params defaults";
  return p;
}

}  // namespace colibri
