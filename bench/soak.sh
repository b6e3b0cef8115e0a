#!/usr/bin/env bash
# A long flight against `colibri emulate` in real time, with the link's faults on (loss, reordering,
# Wi-Fi bursts, video freezes), and `colibri fly`'s resident memory, open file descriptors and link
# queues read every SAMPLE seconds from /proc and its own summary. Fails (status 1) when the
# memory grows by 2 MB or more after the first minute (or the first quarter, if shorter), when the
# descriptors change after it, or when the flight does not fly to its end.
# Usage: [SAMPLE=10] [PORT_BASE=26554] bench/soak.sh [SECONDS (default 3600)] [path/to/colibri]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-3600}
colibri=$(realpath "${2:-$here/build/release/apps/colibri}")
sample=${SAMPLE:-10}
port=${PORT_BASE:-26554}
params="$here/datasets/ardrone_model.yaml"
work=$(mktemp -d)
trap 'kill "$emu" "$fly" 2>/dev/null || true; rm -rf "$work"' EXIT
"$colibri" emulate --params "$params" --mission circle --port-base "$port" --duration $((seconds + 60)) \
  --navdata-loss 0.01 --navdata-reorder 0.02 --burst-every 60 --burst-length 2 --burst-rate 20 --video-freeze 90,92 --battery-drain 0 >"$work/emu.txt" 2>&1 &
emu=$!
sleep 1
"$colibri" fly circle --params "$params" --drone 127.0.0.1 --port-base "$port" --duration "$seconds" \
  --out "$work/flight.csv" >"$work/fly.txt" 2>&1 &
fly=$!
warm=$((seconds / 4 < 60 ? seconds / 4 : 60))
printf '%8s %10s %5s\n' "t (s)" "RSS (kB)" "fds"
rss0="" fds0="" worst_rss=0 fds_changed=0 t=0
while kill -0 "$fly" 2>/dev/null; do
  rss=$(awk '/^VmRSS/ { print $2 }' "/proc/$fly/status" 2>/dev/null || true)
  fds=$(ls "/proc/$fly/fd" 2>/dev/null | wc -l)
  [ -z "$rss" ] && break
  printf '%8d %10d %5d\n' "$t" "$rss" "$fds"
  if [ "$t" -ge "$warm" ]; then
    if [ -z "$rss0" ]; then rss0=$rss fds0=$fds; fi
    [ $((rss - rss0)) -gt "$worst_rss" ] && worst_rss=$((rss - rss0))
    [ "$fds" -ne "$fds0" ] && fds_changed=1
  fi
  sleep "$sample"
  t=$((t + sample))
done
status=0
wait "$fly" || status=$?
kill -INT "$emu" 2>/dev/null || true
wait "$emu" 2>/dev/null || true
tail -n 3 "$work/fly.txt"
echo "growth after ${warm} s: RSS +${worst_rss} kB; descriptors $([ "$fds_changed" -eq 0 ] && echo constant || echo changed)"
fail=0
[ "$status" -ne 0 ] && { echo "soak: colibri fly ended with status $status" >&2; fail=1; }
[ "$worst_rss" -ge 2048 ] && { echo "soak: resident memory grew ${worst_rss} kB after the first ${warm} s" >&2; fail=1; }
[ "$fds_changed" -ne 0 ] && { echo "soak: open file descriptors changed after the first ${warm} s" >&2; fail=1; }
exit "$fail"
