# Navdata of a tud-cor hover flight as ardrone_autonomy logged it, in its own units: altd in mm,
# vx, vy in mm/s, rotX/Y/Z in degrees (expData7_24_8_ardrone_navdata.csv). No commands were logged.
schema: colibri-map/1
time: {column: nav_time_s}
columns:
  vx: {column: vx, scale: 0.001}
  vy: {column: vy, scale: 0.001}
  z: {column: altd, scale: 0.001}
  roll: {column: rotX, scale: 0.017453292519943295}
  pitch: {column: rotY, scale: 0.017453292519943295}
  yaw: {column: rotZ, scale: 0.017453292519943295}
