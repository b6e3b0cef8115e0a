#!/usr/bin/env bash
# The runtime's figures in docs/runtime.md: each of the paper's experiments flown through the whole
# runtime (rendered images, marker vision) on the ardrone plant with datasets/ardrone_model.yaml,
# seeds 1-5; prints the mean over seeds of each row of `colibri report`'s table.
# Usage: [MISSIONS="circle eight"] bench/flight_figures.sh [path/to/colibri] [extra simulate flags...]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
colibri=$(realpath "${1:-$here/build/release/apps/colibri}")
shift || true
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for mission in ${MISSIONS:-circle eight hover waypoints}; do
  for seed in 1 2 3 4 5; do
    "$colibri" simulate "$mission" --params "$here/datasets/ardrone_model.yaml" --seed "$seed" \
      --out "$work/$mission$seed.csv" "$@" >/dev/null
    "$colibri" report "$work/$mission$seed.csv" --out "$work/rep$mission$seed" >"$work/$mission$seed.txt"
  done
  echo "== $mission (mean over seeds 1-5, after 5 s)             x (m)    y (m)    z (m) yaw (rad)"
  for row in "RMSE, reference - truth" "max error, reference - truth" "RMSE, reference - estimate" "RMSE, estimate - truth"; do
    cat "$work/$mission"?.txt | grep "^$row" | awk -v name="$row" '
      { n++; for (i = 0; i < 4; i++) s[i] += $(NF - 3 + i) }
      END { printf "%-50s %8.4f %8.4f %8.4f %9.4f\n", name, s[0] / n, s[1] / n, s[2] / n, s[3] / n }'
  done
  cat "$work/$mission"?.txt | grep "^horizontal position" | awk '
    { n++; split($0, a, "filter RMSE "); split(a[2], b, " "); f += b[1]; split($0, c, "ends "); split(c[2], d, " "); o += d[1] }
    END { printf "%-50s %8.4f m; dead reckoning ends %.3f m off\n", "horizontal position: filter RMSE against truth", f / n, o / n }'
done
