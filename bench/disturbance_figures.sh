#!/usr/bin/env bash
# The figures of docs/runtime.md's "Cancelling the disturbance". First the circle and the eight,
# seeds 1-5, rendered images and the marker vision, flown by datasets/ardrone_model.yaml with the
# filter's horizontal and vertical disturbance states on (and the smaller white acceleration noise
# that lets them learn a push), cancelled or not, predicted over every delay or over z and yaw's
# alone, and with stiffer yaw gains; each case prints bench/flight_figures.sh's rows. Then
# `colibri tune robustness` (the circle at every corner of K +-20 % and delays +-50 ms) for
# disturbance states from slow to fast, predicted over z and yaw's delays or over every one, and with
# z's filter trusting its measurements, its disturbance walking or decaying (and their NEES);
# last, z at its worst corner.
# The last file also flies seeds 6-10 and the corners on seeds 2 and 3. About 7 min on 2 cores.
# Usage: bench/disturbance_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
# with_states OUT DXY DZ QXY QZ [KP KD [DZT]]: the model file with the disturbance states, the
# white acceleration noise of x, y (QXY) and z (QZ), the gains (KP, KD: "x,y,z,yaw") and the
# vertical disturbance's time constant (DZT, s; none: it walks).
with_states() {
  awk -v dxy="$2" -v dz="$3" -v qxy="$4" -v qz="$5" -v kp="${6:-}" -v kd="${7:-}" -v dzt="${8:-}" '
    function gains(v,  g) { split(v, g, ","); return "{x: " g[1] ", y: " g[2] ", z: " g[3] ", yaw: " g[4] "}" }
    /^  process_accel:/ { print "  process_accel: {x: " qxy ", y: " qxy ", z: " qz ", yaw: 0.5}"; next }
    /^  kp:/ && kp != "" { print "  kp: " gains(kp); next }
    /^  kd:/ && kd != "" { print "  kd: " gains(kd); next }
    { print }
    /^    vis_yaw:/ {
      print "  states: {disturbance_xy: " dxy ", disturbance_z: " dz (dzt != "" ? ", disturbance_z_time: " dzt : "") "}" }' \
    "$here/datasets/ardrone_model.yaml" > "$1"
}
run() {
  echo "=== $1"
  MISSIONS="circle eight" SEEDS="${SEEDS:-1 2 3 4 5}" PARAMS=$2 "$here/bench/flight_figures.sh" "$colibri" "${@:3}" |
    grep -v "max error\|estimate - truth"
}
with_states "$work/fast.yaml" 2 10 0.5 0.05
with_states "$work/fast_yaw.yaml" 2 10 0.5 0.05 4,4,3,49 3.5,3.5,3,12
with_states "$work/trusting.yaml" 2 40 0.5 8 6,6,3,49 5,5,5,12
with_states "$work/decaying.yaml" 2 40 0.5 8 6,6,5,49 5,5,7,12 0.6
run "defaults (no disturbance state)" "$here/datasets/ardrone_model.yaml"
run "disturbance states, not cancelled" "$work/fast.yaml" --no-disturbance-cancel
run "disturbance states, cancelled, z and yaw predicted" "$work/fast.yaml"
run "disturbance states, cancelled, every delay predicted" "$work/fast.yaml" --delay-compensation all
run "the same, yaw kp 49, kd 12" "$work/fast_yaw.yaml" --delay-compensation all
run "z's states trusting its measurements, stiffer gains" "$work/trusting.yaml" --delay-compensation all
run "the same, z's disturbance decaying (0.6 s), z kp 5, kd 7" "$work/decaying.yaml" --delay-compensation all
SEEDS="6 7 8 9 10" run "the same on seeds 6-10" "$work/decaying.yaml" --delay-compensation all
for f in trusting decaying; do  # what they do to the filter's consistency
  for m in circle eight; do
    "$colibri" simulate "$m" --params "$work/$f.yaml" --delay-compensation all --out "$work/n.csv" |
      grep -o "NEES mean [0-9.]*" | sed "s/^/$f, $m, seed 1: /"
  done
done

echo "=== robustness: disturbance_xy, disturbance_z, process_accel x/y, z, kp, kd (x,y,z,yaw), delays predicted; circle, seed 1"
for c in "0.1 1 1 0.5 4,4,3,4 3.5,3.5,3,3.5 vertical" "0.3 2 1 0.2 4,4,3,4 3.5,3.5,3,3.5 vertical" \
         "1 5 0.5 0.1 4,4,3,4 3.5,3.5,3,3.5 vertical" "2 10 0.5 0.05 4,4,3,4 3.5,3.5,3,3.5 vertical" \
         "2 10 0.5 0.05 4,4,3,49 3.5,3.5,3,12 all" "2 1 0.5 0.5 4,4,3,49 3.5,3.5,3,12 all" \
         "2 10 0.5 0.5 4,4,3,49 3.5,3.5,3,12 all" "2 40 0.5 8 4,4,3,49 3.5,3.5,3,12 all" \
         "2 40 0.5 8 6,6,3,49 5,5,5,12 all" "2 40 0.5 8 6,6,5,49 5,5,7,12 all" \
         "2 40 0.5 8 6,6,5,49 5,5,7,12 all 0.6"; do
  read -r dxy dz qxy qz kp kd comp dzt <<<"$c"
  with_states "$work/r.yaml" "$dxy" "$dz" "$qxy" "$qz" "$kp" "$kd" "$dzt"
  echo "--- $c"
  "$colibri" tune robustness --params "$work/r.yaml" --delay-compensation "$comp" |
    grep -E "^nominal|^worst corner|^largest|^stable" || true
done
for seed in 2 3; do  # the last one, on other seeds' noise
  echo "--- the same, seed $seed"
  "$colibri" tune robustness --params "$work/r.yaml" --delay-compensation all --seed "$seed" |
    grep -E "^nominal|^largest|^stable" || true
done

echo "=== z at its worst corner (K5 x1.2, K6 x0.8, delays +50 ms; the other constants nominal), circle, seed 1, geometric fixes"
for qz in 0.05 8; do
  with_states "$work/c.yaml" 2 10 0.5 "$qz" 4,4,3,49 3.5,3.5,3,12
  # The `ardrone` plant's keys that put it there (sim::with_model_error): the vertical-speed
  # loop's time constant over K6's factor, its full-scale rate times K5's over K6's, the delay.
  awk '{ print } /^    preset: paper/ { print "    vz_time_constant: 0.3125\n    control_vz_max: 1.38\n    command_delay: 0.11" }' \
    "$work/c.yaml" > "$work/corner.yaml"
  echo "--- disturbance_z 10, process_accel z $qz"
  "$colibri" simulate circle --params "$work/corner.yaml" --geometric --delay-compensation all --out "$work/corner.csv" |
    grep -o "[0-9]* cycles, .* cycles saturated"
  "$colibri" report "$work/corner.csv" --out "$work/repcorner" | grep "^RMSE, reference - truth"
done
