# OptiTrack poses of a tud-cor hover flight (expData10_29_25_optitrack.csv): 120 Hz, metres and
# radians, z up, on a clock of its own (import --align). Its rigid body heads where the drone does.
schema: colibri-map/1
time: {column: ot_time_s}
columns:
  gt_x: {column: x_m}
  gt_y: {column: y_m}
  gt_z: {column: z_m}
  gt_yaw: {column: yaw_rad}
  gt_vx: {derivative: gt_x, window: 0.1}
  gt_vy: {derivative: gt_y, window: 0.1}
  gt_vz: {derivative: gt_z, window: 0.1}
  gt_yawrate: {derivative: gt_yaw, window: 0.1}
