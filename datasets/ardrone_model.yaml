meta:
  schema: colibri-params/1
  created: 2026-01-01T00:00:00Z
  command: colibri ident excite_ardrone_seed1_90s.csv --validate excite_ardrone_seed2_60s.csv --out ardrone_model.yaml
  inputs:
    - path: excite_ardrone_seed1_90s.csv
      sha256: cf557a2d2072c496fc55cdf5030d1abd6f05243b222ba12cb24caf9fda0a83df
    - path: excite_ardrone_seed2_60s.csv
      sha256: ebfc9ff8eca28386846bd4372465830fc44c420eb6892ad82643bc8eda303137
  figures:
    fit_pct_train_vx: 66.51815154370635
    fit_pct_validate_vx: 51.521645772216004
    fit_pct_train_vy: 61.55622345779867
    fit_pct_validate_vy: 61.389067136479
    fit_pct_train_z: 79.42820457190453
    fit_pct_validate_z: 71.94984325409912
    fit10s_pct_train_z: 89.19691621885435
    fit10s_pct_validate_z: 85.68347613091746
    fit_pct_train_yaw: 87.88916014470193
    fit_pct_validate_yaw: 91.38860766227833
    fit10s_pct_train_yaw: 94.34550787814509
    fit10s_pct_validate_yaw: 97.63515851749361
model:
  K1: 2.010801625877149  # m/s^2 per unit u_vx
  K2: 0.38942558325875637  # 1/s
  K3: 1.9658284775390469  # m/s^2 per unit u_vy
  K4: 0.4210392882545046  # 1/s
  K5: 2.005475851887101  # m/s^2 per unit u_z
  K6: 2.864476493250477  # 1/s
  K7: 3.489012504511566  # rad/s^2 per unit u_yaw
  K8: 2.00124970136042  # 1/s
  delay_vx: 0.2849999999999939  # s
  delay_vy: 0.27999999999999403  # s
  delay_z: 0.05999999999999872  # s
  delay_yaw: 0.05999999999999872  # s
  sigma: {K1: 0.006998025843708562, K2: 0.009411643492487647, K3: 0.00701417472900917, K4: 0.010118546380924968, K5: 0.012893136015851894, K6: 0.021859372922416975, K7: 0.004849254864167224, K8: 0.00517848219919699}  # one-sigma uncertainty of each K, from identification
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
    euler_angle_max: 0.20943951023931953  # rad
    control_vz_max: 0.7  # m/s
    control_yaw: 1.7453292519943295  # rad/s
    attitude_frequency: 7  # rad/s
    attitude_damping: 0.7
    drag_linear: 0.25  # 1/s
    drag_quadratic: 0.12  # 1/m
    vz_time_constant: 0.35  # s
    yaw_rate_time_constant: 0.5  # s
    command_delay: 0.06  # s
    altitude_max: 3  # m
    hover_velocity_gain: 2.5  # 1/s
    hover_position_gain: 1.5  # 1/s^2
    hover_fix_speed: 0.05  # m/s
  navdata:
    rate: 200  # Hz
    altitude_noise: 0.01  # m
    altitude_outlier_probability: 0.002
    altitude_outlier_size: 0.3  # m
    velocity_noise: 0.05  # m/s
    velocity_bias: 0.007  # m/s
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
