meta:
  schema: colibri-params/1
  created: 2026-01-01T00:00:00Z
  command: colibri ident excite_ardrone_seed1_90s.csv --validate excite_ardrone_seed2_60s.csv --out ardrone_model.yaml
  inputs:
    - path: excite_ardrone_seed1_90s.csv
      sha256: 22407fcb3f24e4eee580b8b7ec99fbf6ee730d72ebf1884fd0ec2b5d628500f6
    - path: excite_ardrone_seed2_60s.csv
      sha256: 35c60236db99d7a8cfcf6b2648b30083c5939f5179d1a1dd6ae742e552c35db0
  figures:
    fit_pct_train_vx: 85.17946087774911
    fit_pct_validate_vx: 80.22001108890568
    fit_pct_train_vy: 84.1487838275768
    fit_pct_validate_vy: 85.51068606536558
    fit_pct_train_z: 73.70147618945866
    fit_pct_validate_z: 41.298139938510424
    fit10s_pct_train_z: 67.87419498469363
    fit10s_pct_validate_z: 69.12777402896897
    fit_pct_train_yaw: 61.279838537658485
    fit_pct_validate_yaw: 66.74723268922051
    fit10s_pct_train_yaw: 60.40812879479751
    fit10s_pct_validate_yaw: 65.26325401229707
model:
  K1: 4.9271885961953705  # m/s^2 per unit u_vx
  K2: 0.28624378424491026  # 1/s
  K3: 6.742479186799573  # m/s^2 per unit u_vy
  K4: 0.543199725236381  # 1/s
  K5: 2.6181576288861756  # m/s^2 per unit u_z
  K6: 2.5197307397474593  # 1/s
  K7: 2.6614966313324047  # rad/s^2 per unit u_yaw
  K8: 1.51623224604378  # 1/s
  delay_vx: 0.27999999999999403  # s
  delay_vy: 0.27999999999999403  # s
  delay_z: 0.12499999999999734  # s
  delay_yaw: 0.04499999999999904  # s
  sigma: {K1: 0.006345263272562325, K2: 0.0035754126157271316, K3: 0.007659099000172811, K4: 0.003283786655962582, K5: 0.019574223381060282, K6: 0.02387759384281048, K7: 0.007891403730682006, K8: 0.010372543831732176}  # one-sigma uncertainty of each K, from identification
filter:
  process_accel: {x: 1, y: 1, z: 0.5, yaw: 0.5}  # white-noise acceleration, m/s^2/sqrt(Hz) (yaw: rad/s^2/sqrt(Hz))
  position_walk: 0.03  # m/sqrt(s), horizontal position random walk between fixes
  yaw_bias_walk: 0.005  # rad/sqrt(s), random walk of the navdata yaw's offset
  measurement:
    z: 0.02  # m
    yaw: 0.01  # rad
    vx: 0.05  # m/s, body frame
    vy: 0.05  # m/s, body frame
    vis_x: 0.03  # m, world frame
    vis_y: 0.03  # m, world frame
    vis_yaw: 0.05  # rad, heading from the mark's pose
controller:
  kp: {x: 4, y: 4, z: 3, yaw: 4}  # 1/s^2
  kd: {x: 3.5, y: 3.5, z: 3, yaw: 3.5}  # 1/s
  u_max: {vx: 1, vy: 1, z: 1, yaw: 1}  # fraction of the firmware limit
camera:
  width: 640  # px
  height: 360  # px
  fx: 569.883158064802  # px
  fy: 568.007065238522  # px
  cx: 331.403348466206  # px
  cy: 135.879365106014  # px
  distortion: [-0.526629354780687, 0.274357114262035, 0.0211426202132638, -0.0063942451330052, 0]  # plumb_bob k1, k2, p1, p2, k3
  t_b_c: [0.1, 0, 0]  # m, camera centre in the body frame
  mount_rpy: [0, 0, 0]  # rad, relative to looking along x_b
marker:
  points:
    - [-0.15, -0.1, 0]
    - [0.15, -0.1, 0]
    - [0.05, 0.1, 0]
    - [-0.15, 0.1, 0]  # m, blob centres in the mark's frame
  blob_radius: 0.03  # m
  hsv_low: [3, 100, 80]  # OpenCV H 0..180, S, V 0..255
  hsv_high: [25, 255, 255]
  min_blob_area: 15  # px
  position_w: [2.5, 0, 1.2]  # m, origin of the mark's frame in the world
  yaw_w: 3.141592653589793  # rad, direction the mark faces
sim:
  step: 0.005  # s, physics step
  ardrone:
    preset: paper  # docs/simulator.md; the keys below differ from it
  navdata:
    rate: 200  # Hz
    altitude_noise: 0.006  # m
    altitude_noise_tilt: 0.03  # m/rad
    altitude_offset: 0.004  # m
    altitude_offset_time: 10  # s
    altitude_outlier_probability: 0.002
    altitude_outlier_size: 0.3  # m
    velocity_noise: 0.05  # m/s
    velocity_bias: 0.009  # m/s
    velocity_bias_time: 60  # s
    yaw_noise: 0.003  # rad
    yaw_drift: 6e-04  # rad/s
    yaw_drift_time: 120  # s
    attitude_noise: 0.003  # rad
    loss_probability: 0.005
    burst_rate: 0  # 1/s
    burst_duration: 5  # s
    burst_packet_rate: 5  # Hz
  wind:
    mean_w: [0, 0]  # m/s, world frame
    gust_std: 0.2  # m/s
    gust_time: 2  # s
  disturbance:
    height_slow: 0.02  # m, std of the slow height wander
    height_slow_time: 4  # s
    height_fast: 0.04  # m, std of the fast one
    height_fast_time: 0.3  # s
    heading: 0.075  # rad, std of the heading wander
    heading_time: 0.6  # s
  camera:
    rate: 30  # Hz
    latency: 0.1  # s
    max_range: 3.5  # m
    fix_noise: 0.01  # m
    blur_sigma: 0.8  # px
    pixel_noise: 3  # grey levels
    illumination_std: 0.1
    occluder:
      []
  pushes:
    []
