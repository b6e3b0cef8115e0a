#!/usr/bin/env bash
# The runtime's figures in docs/runtime.md: each of the paper's experiments flown through the whole
# runtime (rendered images, marker vision) on the ardrone plant with datasets/ardrone_model.yaml,
# seeds 1-5; prints the mean over seeds of each row of `colibri report`'s table.
# Usage: [MISSIONS="circle eight"] [SEEDS="11 12"] [PARAMS=file.yaml] bench/flight_figures.sh
#        [path/to/colibri] [extra simulate flags...]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
params=$(realpath "${PARAMS:-$here/datasets/ardrone_model.yaml}")
seeds=${SEEDS:-1 2 3 4 5}
for mission in ${MISSIONS:-circle eight hover waypoints}; do
  name=$(basename "$mission" .yaml)  # a builtin, or a mission file
  for seed in $seeds; do
    "$colibri" simulate "$mission" --params "$params" --seed "$seed" \
      --out "$work/$name$seed.csv" "$@" >/dev/null
    "$colibri" report "$work/$name$seed.csv" --out "$work/rep$name$seed" >"$work/$name$seed.txt"
  done
  printf '== %-48s %8s %8s %8s %9s\n' "$name (mean over seeds $seeds, after 5 s)" "x (m)" "y (m)" "z (m)" "yaw (rad)"
  for row in "RMSE, reference - truth" "max error, reference - truth" "RMSE, reference - estimate" "RMSE, estimate - truth"; do
    cat "$work/$name"[0-9]*.txt | grep "^$row" | awk -v name="$row" '
      { n++; for (i = 0; i < 4; i++) s[i] += $(NF - 3 + i) }
      END { printf "%-50s %8.4f %8.4f %8.4f %9.4f\n", name, s[0] / n, s[1] / n, s[2] / n, s[3] / n }'
  done
  cat "$work/$name"[0-9]*.txt | grep "^horizontal position" | awk '
    { n++; split($0, a, "filter RMSE "); split(a[2], b, " "); f += b[1]; split($0, c, "ends "); split(c[2], d, " "); o += d[1] }
    END { printf "%-50s %8.4f m; dead reckoning ends %.3f m off\n", "horizontal position: filter RMSE against truth", f / n, o / n }'
done
