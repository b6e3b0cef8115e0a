#!/usr/bin/env bash
# The figures of docs/runtime.md's "Cancelling the disturbance": the circle and the eight, seeds
# 1-5, rendered images and the marker vision, flown by datasets/ardrone_model.yaml with the filter's
# horizontal and vertical disturbance states on (and the smaller white acceleration noise that
# lets them learn a push), cancelled or not, and predicted over every delay or over z and yaw's
# alone. Each case prints bench/flight_figures.sh's rows. About 4 min on 2 cores.
# Usage: bench/disturbance_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
# The model file with the states on: `states` after the measurement map, process_accel lowered.
awk '/^  process_accel:/ { print "  process_accel: {x: 0.5, y: 0.5, z: 0.05, yaw: 0.5}"; next } { print }
     /^    vis_yaw:/ { print "  states: {disturbance_xy: 2, disturbance_z: 10}" }' \
  "$here/datasets/ardrone_model.yaml" > "$work/disturbance.yaml"
run() {
  echo "=== $1"
  MISSIONS="circle eight" PARAMS=$2 "$here/bench/flight_figures.sh" "$colibri" "${@:3}" |
    grep -v "max error\|estimate - truth"
}
run "defaults (no disturbance state)" "$here/datasets/ardrone_model.yaml"
run "disturbance states, not cancelled" "$work/disturbance.yaml" --no-disturbance-cancel
run "disturbance states, cancelled, z and yaw predicted" "$work/disturbance.yaml"
run "disturbance states, cancelled, every delay predicted" "$work/disturbance.yaml" --delay-compensation all
