# Navdata of the tud-cor hover flight expData10_29_25 as its export holds them: altd in m, vx, vy in
# m/s (ardrone_autonomy's body frame), angles scaled by 2 pi / 180 from degrees (twice the radian
# value, a bug of the exporting script). No commands were logged.
schema: colibri-map/1
time: {column: nav_time_s}
columns:
  vx: {column: vx}
  vy: {column: vy}
  z: {column: altd}
  # Against OptiTrack in hover, rotY follows its pitch (correlation 0.74) and rotZ its heading (0.6).
  # rotX follows its roll (0.72) but about -2.55 rad off, for no reason we know: roll is left out.
  roll: {constant: 0}
  pitch: {column: rotY, scale: 0.5}
  yaw: {column: rotZ, scale: 0.5}
