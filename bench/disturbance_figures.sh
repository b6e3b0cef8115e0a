#!/usr/bin/env bash
# The figures of docs/runtime.md's "Cancelling the disturbance". First the circle and the eight,
# seeds 1-5, rendered images and the marker vision, flown by datasets/ardrone_model.yaml with the
# filter's horizontal and vertical disturbance states on (and the smaller white acceleration noise
# that lets them learn a push), cancelled or not, predicted over every delay or over z and yaw's
# alone, and with stiffer yaw gains; each case prints bench/flight_figures.sh's rows. Then
# `colibri tune robustness` (the circle at every corner of K +-20 % and delays +-50 ms) for
# disturbance states from slow to fast, predicted over z and yaw's delays or over every one. About
# 5 min on 2 cores.
# Usage: bench/disturbance_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
# with_states OUT DXY DZ QXY QZ [KP_YAW KD_YAW]: the model file with the disturbance states, the
# white acceleration noise of x, y (QXY) and z (QZ), and the yaw's gains.
with_states() {
  awk -v dxy="$2" -v dz="$3" -v qxy="$4" -v qz="$5" -v kp="${6:-}" -v kd="${7:-}" '
    /^  process_accel:/ { print "  process_accel: {x: " qxy ", y: " qxy ", z: " qz ", yaw: 0.5}"; next }
    /^  kp:/ && kp != "" { sub(/yaw: [0-9.]+/, "yaw: " kp) }
    /^  kd:/ && kd != "" { sub(/yaw: [0-9.]+/, "yaw: " kd) }
    { print }
    /^    vis_yaw:/ { print "  states: {disturbance_xy: " dxy ", disturbance_z: " dz "}" }' \
    "$here/datasets/ardrone_model.yaml" > "$1"
}
run() {
  echo "=== $1"
  MISSIONS="circle eight" PARAMS=$2 "$here/bench/flight_figures.sh" "$colibri" "${@:3}" |
    grep -v "max error\|estimate - truth"
}
with_states "$work/fast.yaml" 2 10 0.5 0.05
with_states "$work/fast_yaw.yaml" 2 10 0.5 0.05 49 12
run "defaults (no disturbance state)" "$here/datasets/ardrone_model.yaml"
run "disturbance states, not cancelled" "$work/fast.yaml" --no-disturbance-cancel
run "disturbance states, cancelled, z and yaw predicted" "$work/fast.yaml"
run "disturbance states, cancelled, every delay predicted" "$work/fast.yaml" --delay-compensation all
run "the same, yaw kp 49, kd 12" "$work/fast_yaw.yaml" --delay-compensation all

echo "=== robustness: disturbance_xy, disturbance_z, process_accel x/y, z, yaw kp, kd, delays predicted; circle, seed 1"
for c in "0.1 1 1 0.5 4 3.5 vertical" "0.3 2 1 0.2 4 3.5 vertical" "1 5 0.5 0.1 4 3.5 vertical" \
         "2 10 0.5 0.05 4 3.5 vertical" "2 10 0.5 0.05 49 12 all" "2 1 0.5 0.5 49 12 all"; do
  read -r dxy dz qxy qz kp kd comp <<<"$c"
  with_states "$work/r.yaml" "$dxy" "$dz" "$qxy" "$qz" "$kp" "$kd"
  echo "--- $c"
  "$colibri" tune robustness --params "$work/r.yaml" --delay-compensation "$comp" |
    grep -E "^nominal|^worst corner|^largest|^stable" || true
done
