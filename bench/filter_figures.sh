#!/usr/bin/env bash
# The filter-tuning figures in docs/tuning.md: `colibri tune filter` on simulated flights of the
# default drone, from every standard deviation of the filter section scaled by 0.1 and by 10, and
# the filter with the simulator's true sensor noise, untuned, for reference. Prints the command's
# before/after lines per case (also without the fixes' consistency penalty), then the likelihood objective's standard deviations from the defaults.
# Usage: bench/filter_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
model="$here/datasets/ardrone_model.yaml"

# scaled FACTOR OUT: the model file with the eleven tuned standard deviations times FACTOR
# (process_accel x, y, z, yaw; position_walk; measurement z, yaw, vx, vy, vis_x, vis_y).
scaled() {
  awk -v k="$1" '
    function num(s) { return s + 0 }
    /^filter:/ { f = 1 } /^[a-z]/ && !/^filter:/ { f = 0 }
    f && /process_accel:/ {
      match($0, /\{[^}]*\}/); inner = substr($0, RSTART + 1, RLENGTH - 2); n = split(inner, kv, ",")
      out = ""
      for (i = 1; i <= n; i++) { split(kv[i], p, ":"); gsub(/ /, "", p[1]); out = out (i > 1 ? ", " : "") p[1] ": " num(p[2]) * k }
      print "  process_accel: {" out "}"; next }
    f && /^  position_walk:/ { print "  position_walk: " num($2) * k; next }
    f && /^    (z|yaw|vx|vy|vis_x|vis_y):/ { print "    " $1 " " num($2) * k; next }
    { print }' "$model" > "$2"
}
# true_noise OUT: the model file with the measurement noises the simulator draws.
true_noise() {
  local alt yaw vel fix
  alt=$(awk '/altitude_noise:/ { print $2; exit }' "$model")
  yaw=$(awk '/yaw_noise:/ { print $2; exit }' "$model")
  vel=$(awk '/velocity_noise:/ { print $2; exit }' "$model")
  fix=$(awk '/fix_noise:/ { print $2; exit }' "$model")
  awk -v z="$alt" -v w="$yaw" -v v="$vel" -v f="$fix" '
    /^filter:/ { s = 1 } /^[a-z]/ && !/^filter:/ { s = 0 }
    s && /^    z:/ { print "    z: " z; next }
    s && /^    yaw:/ { print "    yaw: " w; next }
    s && /^    (vx|vy):/ { print "    " $1 " " v; next }
    s && /^    (vis_x|vis_y):/ { print "    " $1 " " f; next }
    { print }' "$model" > "$1"
}
scaled 0.1 "$work/x0.1.yaml"
scaled 10 "$work/x10.yaml"
true_noise "$work/true.yaml"
"$colibri" params check "$work/x0.1.yaml" > /dev/null
"$colibri" params check "$work/x10.yaml" > /dev/null
"$colibri" params check "$work/true.yaml" > /dev/null

fly() {  # fly NAME simulate-args...
  local name=$1
  shift
  "$colibri" simulate "$@" --params "$model" --out "$work/$name.csv" > /dev/null
}
tune() {  # tune LOG START EVALS [flags...]
  local log=$1 start=$2 evals=$3
  shift 3
  echo "== $log, start $start, $evals candidates $*"
  "$colibri" tune filter "$work/$log.csv" --params "$work/$start.yaml" --out "$work/$log-$start-tuned.yaml" --max-evals "$evals" "$@" |
    grep -E "^(before|after|objective)"
}
fly circle1 circle --geometric --seed 1
fly eight2 eight --geometric --seed 2
fly circle3 circle --seed 3
tune circle1 x0.1 150
tune circle1 x10 150
tune circle1 x0.1 150 --consistency-weight 0
tune circle1 x10 150 --consistency-weight 0
tune eight2 x0.1 300
tune eight2 x10 300
tune circle3 x0.1 300
tune circle3 x10 300
for log in circle1 eight2 circle3; do
  echo "== $log, the simulator's true sensor noise, untuned"
  "$colibri" tune filter "$work/$log.csv" --params "$work/true.yaml" --out "$work/$log-true.yaml" --max-evals 1 | grep "^before"
done
echo "== circle1, nll from the defaults"
"$colibri" tune filter "$work/circle1.csv" --params "$model" --out "$work/nll.yaml" --objective nll | grep -E "^objective"
awk '/^filter:/ { f = 1 } f && /^  measurement:/ { m = 1; next } f && m && /^    / { printf "  %s %s", $1, $2 } f && m && !/^    / { exit }
     END { print "" }' "$work/nll.yaml"
