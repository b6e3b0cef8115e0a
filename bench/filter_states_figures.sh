#!/usr/bin/env bash
# The figures of the filter's states beyond eq. (5) in docs/runtime.md: the circle and the eight,
# seeds 1-5, rendered images and the marker vision, flown by datasets/ardrone_model.yaml with
# none of the states, and with each added in turn. Per case: the filter's NEES against the truth
# (mean over the five flights of `simulate`'s once-a-second NEES, and of each state's e^2 / P),
# the estimate's horizontal position RMSE against the truth and the tracking RMSE (reference
# minus truth) per axis, both after 5 s. About 2.5 min on 2 cores.
# Usage: bench/filter_states_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
model="$here/datasets/ardrone_model.yaml"

# with_states OUT MAP: the model file with `states: {MAP}` in its filter section.
with_states() {
  awk -v m="$2" '{ print } /^    vis_yaw:/ && m != "" { print "  states: {" m "}" }' "$model" > "$1"
}
# errors LOG: the estimate's x-y position RMSE and the tracking RMSE x, y, z, yaw after 5 s.
errors() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    $c["ref_x"] == "" || $c["gt_x"] == "" { next }
    t0 == "" { t0 = $c["t"] } $c["t"] - t0 < 5 { next }
    { ex = $c["est_x"] - $c["gt_x"]; ey = $c["est_y"] - $c["gt_y"]; p += ex * ex + ey * ey
      for (a = 1; a <= 4; a++) { split("x y z yaw", ax, " "); e = $c["ref_" ax[a]] - $c["gt_" ax[a]]
        if (a == 4) { while (e > 3.14159265358979) e -= 6.28318530717959; while (e < -3.14159265358979) e += 6.28318530717959 }
        s[a] += e * e }
      n++ }
    END { printf "%.4f %.4f %.4f %.4f %.4f\n", sqrt(p / n), sqrt(s[1] / n), sqrt(s[2] / n), sqrt(s[3] / n), sqrt(s[4] / n) }' "$1"
}

cases=("none|" "velocity bias|velocity_bias: 0.009"
       "+ horizontal disturbance|velocity_bias: 0.009, disturbance_xy: 0.1"
       "+ vertical disturbance|velocity_bias: 0.009, disturbance_xy: 0.1, disturbance_z: 0.1"
       "+ altitude offset|velocity_bias: 0.009, disturbance_xy: 0.1, disturbance_z: 0.1, altitude_offset: 0.005, altitude_offset_time: 10"
       "+ heading offset (all)|velocity_bias: 0.009, disturbance_xy: 0.1, disturbance_z: 0.1, altitude_offset: 0.005, altitude_offset_time: 10, heading_offset: 0.1")
echo "| states | mission | NEES mean (95 % band) | e^2/P x, y, z, yaw, vx, vy, vz, yaw rate | estimate x-y RMSE (m) | tracking RMSE x, y, z (m), yaw (rad) |"
echo "|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  name=${c%%|*}
  with_states "$work/p.yaml" "${c#*|}"
  for mission in circle eight; do
    for seed in 1 2 3 4 5; do
      "$colibri" simulate "$mission" --params "$work/p.yaml" --seed "$seed" --out "$work/$mission$seed.csv" |
        awk '/NEES mean/ { for (i = 1; i <= NF; i++) { if ($i == "mean") m = $(i + 1); if ($i == "samples") n = $(i - 1) }
                           sub(/.*variance: /, ""); print m, n, $2, $4, $6, $8, $10, $12, $14, $17 }' > "$work/nees$seed"
      errors "$work/$mission$seed.csv" > "$work/err$seed"
    done
    cat "$work"/nees? | awk -v name="$name" -v mission="$mission" '
      { m += $1 * $2; n += $2; for (i = 3; i <= 10; i++) s[i] += $i }
      END { half = 1.96 * sqrt(16 / n); printf "| %s | %s | %.2f (%.2f-%.2f) |", name, mission, m / n, 8 - half, 8 + half
            for (i = 3; i <= 10; i++) printf " %.2f", s[i] / NR; printf " |" }'
    cat "$work"/err? | awk '{ for (i = 1; i <= 5; i++) s[i] += $i }
      END { printf " %.4f | %.4f, %.4f, %.4f, %.4f |\n", s[1] / NR, s[2] / NR, s[3] / NR, s[4] / NR, s[5] / NR }'
  done
done
