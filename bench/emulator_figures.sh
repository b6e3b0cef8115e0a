#!/usr/bin/env bash
# The emulator's figure in docs/real-drone.md: the circle and the figure eight flown by `colibri
# fly` over the AR.Drone protocol against `colibri emulate` (loopback, real time), next to the
# same missions and seeds flown in-process by `colibri simulate`. Prints each one's RMSE of
# reference minus estimate (the paper's measure; a flight over the protocol has no ground truth)
# after 5 s, the ratio, and for each mission the RMSE over all its seeds' flights (the root mean
# square of their RMSEs: the flights are equally long) and its ratio.
# Usage: [SEEDS="1 2 3"] [PORT_BASE=25554] bench/emulator_figures.sh [path/to/colibri]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
colibri=$(realpath "${1:-$here/build/release/apps/colibri}")
params="$here/datasets/ardrone_model.yaml"
port=${PORT_BASE:-25554}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
row() { grep "^RMSE, reference - estimate" "$1" | awk '{ print $(NF - 3), $(NF - 2), $(NF - 1), $NF }'; }
printf '%-34s %8s %8s %8s %9s\n' "RMSE ref - estimate, after 5 s" "x (m)" "y (m)" "z (m)" "yaw (rad)"
ratio() { awk -v a="$1" -v b="$2" -v label="$3" 'BEGIN { split(a, s, " "); split(b, f, " ");
  printf "%-34s %8.2f %8.2f %8.2f %9.2f\n", label, f[1] / s[1], f[2] / s[2], f[3] / s[3], f[4] / s[4] }'; }
for mission in circle eight; do
  sim_sq="0 0 0 0" fly_sq="0 0 0 0" n=0
  for seed in ${SEEDS:-1 2 3}; do
    "$colibri" simulate "$mission" --params "$params" --seed "$seed" --out "$work/sim.csv" >/dev/null
    "$colibri" report "$work/sim.csv" --out "$work/rs" >"$work/sim.txt"
    "$colibri" emulate --params "$params" --mission "$mission" --seed "$seed" --port-base "$port" --duration 100 \
      >"$work/emu.txt" 2>&1 &
    emu=$!
    sleep 1
    "$colibri" fly "$mission" --params "$params" --drone 127.0.0.1 --port-base "$port" --out "$work/fly.csv" 2>/dev/null >"$work/fly.out"
    kill "$emu" 2>/dev/null || true
    wait "$emu" 2>/dev/null || true
    "$colibri" report "$work/fly.csv" --out "$work/rf" >"$work/fly.txt"
    read -r sx sy sz sw < <(row "$work/sim.txt")
    read -r fx fy fz fw < <(row "$work/fly.txt")
    printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$mission seed $seed, in-process" "$sx" "$sy" "$sz" "$sw"
    printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$mission seed $seed, over the protocol" "$fx" "$fy" "$fz" "$fw"
    ratio "$sx $sy $sz $sw" "$fx $fy $fz $fw" "  ratio"
    sim_sq=$(awk -v a="$sim_sq" -v b="$sx $sy $sz $sw" 'BEGIN { split(a, s, " "); split(b, e, " "); for (i = 1; i <= 4; ++i) printf "%.10g ", s[i] + e[i] * e[i] }')
    fly_sq=$(awk -v a="$fly_sq" -v b="$fx $fy $fz $fw" 'BEGIN { split(a, s, " "); split(b, e, " "); for (i = 1; i <= 4; ++i) printf "%.10g ", s[i] + e[i] * e[i] }')
    n=$((n + 1))
  done
  rms() { awk -v a="$1" -v n="$n" 'BEGIN { split(a, s, " "); for (i = 1; i <= 4; ++i) printf "%.6f ", sqrt(s[i] / n); print "" }'; }
  read -r sx sy sz sw < <(rms "$sim_sq")
  read -r fx fy fz fw < <(rms "$fly_sq")
  printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$mission, $n seeds, in-process" "$sx" "$sy" "$sz" "$sw"
  printf '%-34s %8.4f %8.4f %8.4f %9.4f\n' "$mission, $n seeds, over the protocol" "$fx" "$fy" "$fz" "$fw"
  ratio "$sx $sy $sz $sw" "$fx $fy $fz $fw" "  ratio"
done
