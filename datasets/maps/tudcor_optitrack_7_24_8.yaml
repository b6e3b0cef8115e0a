# OptiTrack poses of the tud-cor hover flight expData7_24_8 (expData7_24_8_optitrack.csv): 120 Hz,
# metres and radians, z up, on a clock of its own (import --align). This flight's rigid body has its
# x axis along the drone's left side (the navdata's body velocities are its velocities turned by
# 90 deg, correlation 0.54-0.65 in hover): the drone heads 90 deg clockwise of it.
schema: colibri-map/1
time: {column: ot_time_s}
columns:
  gt_x: {column: x_m}
  gt_y: {column: y_m}
  gt_z: {column: z_m}
  gt_yaw: {column: yaw_rad, offset: -1.5707963267948966}
  gt_vx: {derivative: gt_x, window: 0.1}
  gt_vy: {derivative: gt_y, window: 0.1}
  gt_vz: {derivative: gt_z, window: 0.1}
  gt_yawrate: {derivative: gt_yaw, window: 0.1}
