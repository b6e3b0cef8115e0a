#!/usr/bin/env bash
# The identification flight's figures in docs/ident.md: `fly excite` (the runtime's controller
# holding its estimate while the excitation runs) against `simulate excite` (a pilot that sees the
# truth: open loop in the noise), each flight identified alone and validated on the next seed's.
# Per hold gain and amplitude it prints, over the seeds, the mean of every K and delay against the
# open-loop mean, the seeds' spread, the held-out fit % against the open-loop's, the fewest sign
# changes of a channel, and how far the truth went from the hold point. The sweep behind the
# defaults: GAINS="0.4 0.6 0.8" AMPLITUDES="0.3 0.4 0.5" (13 min).
# Usage: [BACKEND=sim|emulator] [SEEDS="1 2 3 4"] [GAINS="0.6"] [AMPLITUDES="0.4"] [DURATION=120]
#        [IDENT_ARGS="--disturbance"] [PORT_BASE=26554] bench/excite_ident.sh [path/to/colibri]
# BACKEND=emulator flies `colibri fly excite --lockstep` against `colibri emulate --lockstep`.
# IDENT_ARGS go to every `colibri ident` (both kinds of flight).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
colibri=$(realpath "${1:-$here/build/release/apps/colibri}")
params="$here/datasets/ardrone_model.yaml"
backend=${BACKEND:-sim}
seeds=(${SEEDS:-1 2 3 4})
duration=${DURATION:-120}
port=${PORT_BASE:-26554}
work=$(mktemp -d)
trap 'pkill -f "emulate.*--port-base $port" 2>/dev/null || true; rm -rf "$work"' EXIT

# One closed-loop flight: the log, and the truth (x y z of every physics step or row) beside it.
fly_excite() {  # seed gain amplitude out
  if [ "$backend" = emulator ]; then
    "$colibri" emulate --params "$params" --mission excite --seed "$1" --lockstep --port-base "$port" \
      --duration $((duration + 60)) --truth "$4.truth.csv" >"$4.emu.txt" 2>&1 &
    local emu=$!
    sleep 0.5
    "$colibri" fly excite --params "$params" --lockstep --drone 127.0.0.1 --port-base "$port" --duration "$duration" \
      --seed "$1" --hold-gain "$2" --amplitude "$3" --out "$4" >"$4.txt" 2>/dev/null || true
    kill "$emu" 2>/dev/null || true
    wait "$emu" 2>/dev/null || true
  else
    "$colibri" simulate excite --pilot runtime --params "$params" --duration "$duration" --seed "$1" --hold-gain "$2" \
      --amplitude "$3" --out "$4" >"$4.txt" || true
    cp "$4" "$4.truth.csv"
  fi
}
# The table's rows of `colibri ident`: per axis, gain K, damping K, delay, held-out fit %; "-" for an
# axis not identified.
ident_row() {  # train validate
  { "$colibri" ident "$1" --validate "$2" --out "$work/model.yaml" ${IDENT_ARGS:-} 2>/dev/null || true; } |
    awk '$1 ~ /^(vx|vy|z|yaw)$/ { if ($0 ~ /not identified/) printf "- - - - "; else printf "%s %s %s %s ", $3, $7, $10, $15 } END { print "" }'
}
# Sign changes per channel (the runtime's summary line), the fewest.
fewest_sign_changes() { sed -n 's/.*sign changes u_vx \([0-9]*\) u_vy \([0-9]*\) u_z \([0-9]*\) u_yaw \([0-9]*\).*/\1 \2 \3 \4/p' "$1" |
  awk '{ m = $1; for (i = 2; i <= 4; ++i) if ($i < m) m = $i; print m }'; }
# m: the truth's farthest from the hold point along x or y, and its z range, while above 0.3 m
# (through the brake and the landing: what the box watches).
truth_extent() { awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  $(c["gt_z"]) > 0.3 { x = $(c["gt_x"]); y = $(c["gt_y"]); z = $(c["gt_z"]); if (x < 0) x = -x; if (y < 0) y = -y;
  if (x > m) m = x; if (y > m) m = y; if (!n++ || z < lo) lo = z; if (z > hi) hi = z } END { printf "%.2f %.2f %.2f\n", m, lo, hi }' "$1"; }

n=${#seeds[@]}
for i in "${!seeds[@]}"; do
  "$colibri" simulate excite --params "$params" --duration "$duration" --seed "${seeds[$i]}" --out "$work/ol$i.csv" >"$work/ol$i.txt"
done
for i in "${!seeds[@]}"; do ident_row "$work/ol$i.csv" "$work/ol$(((i + 1) % n)).csv"; done >"$work/ol.rows"
names="K1 K2 d_vx fit_vx K3 K4 d_vy fit_vy K5 K6 d_z fit_z K7 K8 d_yaw fit_yaw"
summarize() {  # rows file -> mean and spread (max - min over mean) per column
  awk -v names="$names" '{ for (i = 1; i <= NF; ++i) if ($i != "-") { s[i] += $i; k[i]++; if (!(i in lo) || $i < lo[i]) lo[i] = $i; if (!(i in hi) || $i > hi[i]) hi[i] = $i } }
    END { for (i = 1; i <= 16; ++i) printf "%s %s %s\n", i, (k[i] ? s[i] / k[i] : "nan"), (k[i] ? k[i] : 0) " " (k[i] ? hi[i] - lo[i] : 0) }' "$1"; }
summarize "$work/ol.rows" >"$work/ol.sum"
echo "open loop (simulate excite, $n seeds of $duration s), per seed: K1 K2 d_vx fit_vx K3 K4 d_vy fit_vy K5 K6 d_z fit_z K7 K8 d_yaw fit_yaw"
cat "$work/ol.rows"
for g in ${GAINS:-0.6}; do
  for a in ${AMPLITUDES:-0.4}; do
    sc=100000 far=0 zlo=10 zhi=0 hovers=0
    for i in "${!seeds[@]}"; do
      fly_excite "${seeds[$i]}" "$g" "$a" "$work/cl$i.csv"
      grep -h "ended early" "$work/cl$i.csv.txt" | sed "s/^/  seed ${seeds[$i]}: /" || true
      s=$(fewest_sign_changes "$work/cl$i.csv.txt"); [ "$s" -lt "$sc" ] && sc=$s
      read -r r lo hi < <(truth_extent "$work/cl$i.csv.truth.csv")
      far=$(awk -v a="$far" -v b="$r" 'BEGIN { print (b > a ? b : a) }')
      zlo=$(awk -v a="$zlo" -v b="$lo" 'BEGIN { print (b < a ? b : a) }')
      zhi=$(awk -v a="$zhi" -v b="$hi" 'BEGIN { print (b > a ? b : a) }')
    done
    for i in "${!seeds[@]}"; do ident_row "$work/cl$i.csv" "$work/cl$(((i + 1) % n)).csv"; done >"$work/cl.rows"
    summarize "$work/cl.rows" >"$work/cl.sum"
    # The same models judged on the same flights: each fly excite model on the next seed's
    # open-loop flight, where the open-loop models were judged.
    for i in "${!seeds[@]}"; do ident_row "$work/cl$i.csv" "$work/ol$(((i + 1) % n)).csv"; done >"$work/x.rows"
    summarize "$work/x.rows" >"$work/x.sum"
    echo
    echo "$backend, hold gain $g, amplitude $a: fewest sign changes $sc; the truth within $far m of the hold point along x and y, z $zlo..$zhi m"
    echo "per seed:"
    cat "$work/cl.rows"
    printf '%-8s %10s %10s %9s %12s %12s\n' "" "open loop" "fly excite" "diff" "spread ol" "spread fly"
    paste "$work/ol.sum" "$work/cl.sum" | awk -v names="$names" 'BEGIN { split(names, nm, " ") }
      { i = $1; a = $2; b = $6; fit = (i % 4 == 0); dly = (i % 4 == 3);
        if (fit) printf "%-8s %10.1f %10.1f %8.1f pt %9.1f pt %9.1f pt\n", nm[i], a, b, b - a, $4, $8;
        else if (dly) printf "%-8s %10.3f %10.3f %6.0f ms %9.0f ms %9.0f ms\n", nm[i], a, b, 1000 * (b - a), 1000 * $4, 1000 * $8;
        else printf "%-8s %10.4f %10.4f %8.1f %% %10.1f %% %10.1f %%\n", nm[i], a, b, 100 * (b - a) / a, 100 * $4 / a, 100 * $8 / b }'
    # The plant's own z and yaw constants (its first-order loops: exact), which both fits miss the
    # same way: the air's wander fed back by whichever pilot holds the drone.
    read -r k5 k6 k7 k8 dz dyaw < <(sed -n 's/^plant z, yaw *K5 \([^ ]*\)  K6 \([^ ]*\)  K7 \([^ ]*\)  K8 \([^,]*\), delays \([^ ]*\) s and \([^ ]*\) s.*/\1 \2 \3 \4 \5 \6/p' "$work/ol0.txt")
    echo "against the plant's own z and yaw loops (exact): plant, open loop, fly excite, each off the plant"
    paste "$work/ol.sum" "$work/cl.sum" | awk -v names="$names" -v k="$k5 $k6 $dz 0 $k7 $k8 $dyaw" 'BEGIN { split(names, nm, " "); split(k, kv, " ") }
      $1 >= 9 && $1 % 4 != 0 { t = kv[$1 - 8]; a = $2; b = $6;
        if ($1 % 4 == 3) printf "%-8s %8.3f %8.3f %8.3f %6.0f ms %6.0f ms\n", nm[$1], t, a, b, 1000 * (a - t), 1000 * (b - t);
        else printf "%-8s %8.4f %8.4f %8.4f %7.1f %% %7.1f %%\n", nm[$1], t, a, b, 100 * (a - t) / t, 100 * (b - t) / t }'
    echo "held-out fit % on the open-loop flights, of the open-loop models and of the fly excite models:"
    paste "$work/ol.sum" "$work/x.sum" | awk -v names="$names" 'BEGIN { split(names, nm, " ") }
      $1 % 4 == 0 { printf "%-8s %10.1f %10.1f %8.1f pt\n", nm[$1], $2, $6, $6 - $2 }'
  done
done
