# The neroUFV lab's pulse tests of an AR.Drone 2.0 (one PCMD channel pulsed at a time, OptiTrack),
# as in ../shared/fixtures/ardrone/pulses: host time, the AT*PCMD arguments as sent, the sonar and
# the motion-capture pose. Its navdata velocities were unusable, so vx, vy come from the pose. Each
# run begins with its first pulse, from a hover: identify with `colibri ident --from-hover`.
schema: colibri-map/1
time: {column: t_s}
columns:
  # AT*PCMD's own signs (docs/conventions.md): pitch > 0 is nose up (backwards), roll > 0 tilts
  # right, yaw > 0 turns clockwise seen from above.
  u_vx: {column: cmd_pitch, scale: -1}
  u_vy: {column: cmd_roll, scale: -1}
  u_z: {column: cmd_gaz}
  u_yaw: {column: cmd_yaw, scale: -1}
  gt_x: {column: opt_x_m}
  gt_y: {column: opt_y_m}
  gt_z: {column: opt_z_m}
  gt_yaw: {column: opt_psi_rad}
  # About 30 Hz with jitter: a 0.15 s line through 4-6 samples.
  gt_vx: {derivative: gt_x, window: 0.15}
  gt_vy: {derivative: gt_y, window: 0.15}
  gt_vz: {derivative: gt_z, window: 0.15}
  gt_yawrate: {derivative: gt_yaw, window: 0.15}
  vx: {body: x, world: [gt_vx, gt_vy], yaw: gt_yaw}
  vy: {body: y, world: [gt_vx, gt_vy], yaw: gt_yaw}
  # The sonar (nav_alt_m) is logged stale: 30-45 distinct values in 12 s, one held for up to
  # 1.7 s. The motion capture is the height here.
  z: {column: opt_z_m}
  roll: {column: opt_phi_rad}
  pitch: {column: opt_theta_rad}
  yaw: {column: opt_psi_rad}
