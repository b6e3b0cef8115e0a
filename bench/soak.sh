#!/usr/bin/env bash
# A long flight against `colibri emulate`: bench/soak.yaml (circle, eight and hover, looped) with the
# link's faults on (1 % loss, 2 % reordering, a 2 s Wi-Fi burst at 20 Hz every minute, a 2 s video
# freeze every 90 s), in lockstep (REALTIME=1: in real time). `colibri fly --gauges` reads its queues,
# resident memory and open descriptors every GAUGES_EVERY seconds of flight. Fails (status 1) when,
# after the first minute (or the first quarter, if shorter): the memory grows by 2 MB or more, the
# descriptors change, a queue passes its bound or its first minute's largest (2 % and 2 entries
# over), or navdata overflow; or when the flight does not fly to its end.
# Usage: [REALTIME=1] [GAUGES_EVERY=60] [PORT_BASE=26554] bench/soak.sh [SECONDS (default 3600)] [path/to/colibri]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-3600}
colibri=$(realpath "${2:-$here/build/release/apps/colibri}")
every=${GAUGES_EVERY:-60}
port=${PORT_BASE:-26554}
params="$here/datasets/ardrone_model.yaml"
mission="$here/bench/soak.yaml"
lockstep=(--lockstep)
[ "${REALTIME:-0}" = 1 ] && lockstep=()
work=$(mktemp -d)
emu="" fly=""
trap 'kill $emu $fly 2>/dev/null || true; rm -rf "$work"' EXIT
"$colibri" emulate --params "$params" --mission "$mission" --port-base "$port" "${lockstep[@]}" --navdata-loss 0.01 \
  --navdata-reorder 0.02 --burst-every 60 --burst-length 2 --burst-rate 20 --freeze-every 90 --freeze-length 2 \
  --battery-drain 0 >"$work/emu.txt" 2>&1 &
emu=$!
sleep 1
start=$(date +%s)
status=0
"$colibri" fly "$mission" --params "$params" --drone 127.0.0.1 --port-base "$port" "${lockstep[@]}" --duration "$seconds" \
  --out "$work/flight.csv" --gauges "$work/gauges.csv" --gauges-every "$every" >"$work/fly.txt" 2>&1 &
fly=$!
wait "$fly" || status=$?
fly=""
wall=$(($(date +%s) - start))
kill -INT "$emu" 2>/dev/null || true
wait "$emu" 2>/dev/null || true
emu=""
tail -n 2 "$work/fly.txt"
echo "flown in $wall s of wall time ($([ ${#lockstep[@]} -gt 0 ] && echo lockstep || echo real time))"
warm=$((seconds / 4 < 60 ? seconds / 4 : 60))
[ -f "$work/gauges.csv" ] || { echo "soak: no gauges written" >&2; cat "$work/fly.txt" >&2; exit 1; }
# Columns: 1 t_s, 2 mission_s, 3 rss_kb, 4 fds, 5 navdata_queue_peak, 6 navdata_queue_bound,
# 7 navdata_overflow, 8 image_queue_peak, 9 image_queue_bound, 10 filter_history_peak,
# 11 commands_peak, 12 attitudes_peak, 13 log_buffer_bytes, 14 latency_cycles.
fail=0
awk -F, -v warm="$warm" '
  NR == 1 { next }
  { printf "%8.0f %10d %4d %5d/%d %3d/%d %6d %6d %6d %8d\n", $2, $3, $4, $5, $6, $8, $9, $10, $11, $12, $13 }
  $5 > $6 || $8 > $9 { bad = bad sprintf("a queue past its bound at %.0f s\n", $2) }
  $7 > 0 { overflow = $7 }
  $2 <= warm + 1e-6 { rss0 = $3; fds0 = $4; for (c = 10; c <= 13; ++c) if ($c > w[c]) w[c] = $c; next }
  rss0 == "" { next }
  { if ($3 - rss0 > grow) grow = $3 - rss0
    if ($4 != fds0) bad = bad sprintf("descriptors %d at %.0f s, %d after the first %d s\n", $4, $2, fds0, warm)
    for (c = 10; c <= 12; ++c) if ($c > 1.02 * w[c] + 2) bad = bad sprintf("column %d grew to %d at %.0f s, from %d\n", c, $c, $2, w[c])
    if ($13 > 65536) bad = bad sprintf("the log buffer held %d bytes at %.0f s\n", $13, $2) }
  END {
    if (rss0 == "") { print "soak: no reading after the first " warm " s" > "/dev/stderr"; exit 1 }
    printf "growth after %d s: RSS +%d kB; navdata overflow %d\n", warm, grow, overflow
    if (grow >= 2048) bad = bad sprintf("resident memory grew %d kB after the first %d s\n", grow, warm)
    if (overflow > 0) bad = bad sprintf("%d navdata packets overflowed the queue\n", overflow)
    if (bad != "") { printf "soak: %s", bad > "/dev/stderr"; exit 1 }
  }' "$work/gauges.csv" | {
  printf '%8s %10s %4s %9s %7s %6s %6s %6s %8s\n' "t (s)" "RSS (kB)" "fds" "navdata" "images" "filter" "cmds" "att" "log (B)"
  cat
} || fail=1
[ "$status" -ne 0 ] && { echo "soak: colibri fly ended with status $status" >&2; fail=1; }
exit "$fail"
