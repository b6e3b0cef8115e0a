#!/usr/bin/env bash
# The gain-tuning figures in docs/tuning.md: tunes kp and kd with `colibri tune gains` on the
# ardrone plant (default missions circle, eight and waypoints, seeds 1-4), then flies the tuned and
# the default gains with rendered images and the marker vision on seeds 11-15, which tuning did not
# see: the held-out mission datasets/missions/lissajous.yaml and the paper's circle and eight.
# Prints each mission's RMSE (reference - truth, after 5 s, mean over the seeds) with both gains
# and the change.
# Usage: bench/gain_figures.sh [path/to/colibri] [extra tune gains flags...]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
"$colibri" tune gains --params "$here/datasets/ardrone_model.yaml" --plant ardrone --out "$work/tuned.yaml" "$@"
rmse() {  # rmse PARAMS MISSION: the mean RMSE row over seeds 11-15
  SEEDS="11 12 13 14 15" MISSIONS="$2" PARAMS="$1" "$here/bench/flight_figures.sh" "$colibri" |
    grep "^RMSE, reference - truth" | awk '{ print $(NF - 3), $(NF - 2), $(NF - 1), $NF }'
}
printf '%-34s %8s %8s %8s %9s\n' "RMSE after 5 s, seeds 11-15" "x (m)" "y (m)" "z (m)" "yaw (rad)"
for mission in "$here/datasets/missions/lissajous.yaml" circle eight; do
  name=$(basename "$mission" .yaml)
  read -r dx dy dz dw < <(rmse "$here/datasets/ardrone_model.yaml" "$mission")
  read -r tx ty tz tw < <(rmse "$work/tuned.yaml" "$mission")
  printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$name, default gains" "$dx" "$dy" "$dz" "$dw"
  printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$name, tuned gains" "$tx" "$ty" "$tz" "$tw"
  awk -v n="$name" -v a="$dx $dy $dz $dw" -v b="$tx $ty $tz $tw" 'BEGIN {
    split(a, d, " "); split(b, t, " "); m = 0
    for (i = 1; i <= 4; i++) { c[i] = 100 * (t[i] - d[i]) / d[i]; m += c[i] / 4 }
    printf "%-34s %7.0f%% %7.0f%% %7.0f%% %8.0f%%   (mean of the axes %.0f%%)\n", n ", change", c[1], c[2], c[3], c[4], m }'
done
grep -A9 "^controller:" "$work/tuned.yaml"
