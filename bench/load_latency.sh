#!/usr/bin/env bash
# docs/performance.md's navdata-to-PCMD latency on a busy ground station: bench_link's
# BM_NavdataToPcmdLatency (colibri fly's path against the emulator over loopback, 20 s of hover
# with video) while stress-ng keeps every core busy with CPU and memory load, with real-time
# scheduling (run as root) and without it (the same with CAP_SYS_NICE out of its bounding set, by
# util-linux's setpriv). Needs stress-ng (apt-get install stress-ng).
# Usage: bench/load_latency.sh [path/to/bench_link]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bench=$(realpath "${1:-$here/build/release/bench/bench_link}")
command -v stress-ng >/dev/null || { echo "load_latency.sh: needs stress-ng (apt-get install stress-ng)" >&2; exit 2; }
cores=$(nproc)
run() {  # run LABEL [command prefix...]: one latency run under load, its counters
  local label=$1
  shift
  # The load at the lowest priority: the emulator in the benchmark (the drone's own work, at nice 10)
  # must still run, or the take-off fails; the link and the control loop compete with it.
  nice -n 19 stress-ng --cpu "$cores" --vm 1 --vm-bytes 256M --timeout 60s --quiet &
  local load=$!
  sleep 2
  "$@" "$bench" --benchmark_filter='BM_NavdataToPcmdLatency/video:1/view:0' --benchmark_format=console 2>/dev/null |
    awk -v l="$label" '/BM_NavdataToPcmdLatency/ { printf "%-28s %s\n", l, $0 }'
  kill "$load" 2>/dev/null || true
  wait "$load" 2>/dev/null || true
}
echo "navdata to PCMD, hover with video, $cores cores loaded by stress-ng (--cpu $cores --vm 1)"
run "real-time (SCHED_FIFO)"
run "no real-time" setpriv --bounding-set -sys_nice
