#!/usr/bin/env bash
# The consistency figures in docs/tuning.md: `colibri tune filter` (truth objective, 300
# candidates) on a rendered circle (seed 1, the marker vision, the mark's headings in the log),
# from datasets/ardrone_model.yaml with the filter's extra states off, on but the heading offset,
# or all on, with and without
# the states' consistency penalty (--state-weight); each tuned file then flies the circle and the
# eight on seeds 2-5, which tuning did not see. Prints the replay's figures after tuning and the
# held-out flights' NEES (`simulate`'s once-a-second NEES, pooled over the four flights, with the
# band of that many samples and the range of the flights' own means) and each state's e^2 / P.
# About 8 min on 2 cores.
# Usage: [CASES="heading 0.02;on 0.01"] bench/consistency_figures.sh [path/to/colibri]
# CASES: the rows to run, each "states weight" (states off, on or heading), ";"-separated.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
model="$here/datasets/ardrone_model.yaml"
all="velocity_bias: 0.009, disturbance_xy: 0.1, disturbance_z: 0.1, altitude_offset: 0.005, altitude_offset_time: 10"
awk '{ print }' "$model" > "$work/off.yaml"
awk -v m="$all" '{ print } /^    vis_yaw:/ { print "  states: {" m "}" }' "$model" > "$work/on.yaml"
awk -v m="$all, heading_offset: 0.1" '{ print } /^    vis_yaw:/ { print "  states: {" m "}" }' "$model" > "$work/heading.yaml"
"$colibri" simulate circle --params "$model" --seed 1 --out "$work/circle1.csv" > /dev/null
IFS=';' read -r -a cases <<< "${CASES:-off 0;off 0.01;on 0;on 0.01;on 0.03;heading 0.01;heading 0.015;heading 0.02;heading 0.03}"
for c in "${cases[@]}"; do
  set -- $c
  echo "== extra states $1 (heading: all on, the heading offset too), --state-weight $2"
  "$colibri" tune filter "$work/circle1.csv" --params "$work/$1.yaml" --state-weight "$2" --out "$work/t.yaml" |
    sed -n 's/^after: \(position RMSE [^;]*\);.*NEES mean \([^ ]*\) .*samples in band; \([^)]*\)).*/replay after tuning: \1; NEES mean \2; \3/p'
  for mission in circle eight; do
    for seed in 2 3 4 5; do
      "$colibri" simulate "$mission" --params "$work/t.yaml" --seed "$seed" --out "$work/f.csv" |
        awk '/NEES mean/ { for (i = 1; i <= NF; i++) { if ($i == "mean") m = $(i + 1); if ($i == "samples") n = $(i - 1) }
                           sub(/.*variance: /, ""); print m, n, $2, $4, $6, $8, $10, $12, $14, $17 }'
    done | awk -v mission="$mission" '
      { m += $1 * $2; n += $2; for (i = 3; i <= 10; i++) s[i] += $i; if (NR == 1 || $1 < lo) lo = $1; if ($1 > hi) hi = $1 }
      END { half = 1.96 * sqrt(16 / n); printf "held-out %s, seeds 2-5: NEES mean %.2f (band %.2f-%.2f; per seed %.2f-%.2f); e^2/P", mission, m / n, 8 - half, 8 + half, lo, hi
            split("x y z yaw vx vy vz yaw_rate", name, " "); for (i = 3; i <= 10; i++) printf " %s %.2f", name[i - 2], s[i] / NR; print "" }'
  done
done
