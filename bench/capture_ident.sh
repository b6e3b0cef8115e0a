#!/usr/bin/env bash
# The capture figure in docs/real-drone.md: a real-time `colibri emulate` session flown by a client
# that is not colibri (bench/other_client.py: take-off, 130 s of random AT*PCMD, landing), recorded
# with tcpdump on the loopback interface, imported and identified, against the identification of
# the emulator's own record of the same session (--truth: the drone's clock, the commands it
# applied). Also identifies the same rows on their arrival times, which is what the import gave
# before it read the drone's clock. Needs root (or CAP_NET_RAW) for tcpdump, and python3.
# LOAD_CPUS=N runs stress-ng on N CPUs through the flight: the jitter of a busy ground station.
# Usage: [SECONDS_FLOWN=130] [SEED=1] [PORT_BASE=26554] [LOAD_CPUS=2] bench/capture_ident.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
params="$here/datasets/ardrone_model.yaml"
port=${PORT_BASE:-26554}
seconds=${SECONDS_FLOWN:-130}
command -v tcpdump >/dev/null || { echo "capture_ident.sh: needs tcpdump (apt-get install tcpdump)" >&2; exit 1; }
"$colibri" emulate --params "$params" --port-base "$port" --no-video --duration "$((seconds + 40))" \
  --truth "$work/truth.csv" >"$work/emu.txt" 2>&1 &
emu=$!
tcpdump -i lo -U -w "$work/cap.pcap" "udp and (port $port or port $((port + 2)))" 2>"$work/tcpdump.txt" &
dump=$!
load=
if [ -n "${LOAD_CPUS:-}" ]; then
  stress-ng --cpu "$LOAD_CPUS" --timeout "$((seconds + 20))" --quiet &
  load=$!
fi
sleep 1
python3 "$here/bench/other_client.py" --port-base "$port" --seconds "$seconds" --seed "${SEED:-1}"
[ -z "$load" ] || { kill "$load"; wait "$load" || true; }
sleep 1
kill -INT "$dump"
wait "$dump" || true
kill -INT "$emu"
wait "$emu" || true
"$colibri" import "$work/cap.pcap" --port-base "$port" --out "$work/all.csv"
"$colibri" import "$work/cap.pcap" --port-base "$port" --excitation-only --out "$work/imported.csv"
"$colibri" log trim "$work/truth.csv" --excitation-only --out "$work/truth_ex.csv" >/dev/null
# The imported rows re-stamped with their arrival times (t_rx): the jitter a capture carries.
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "t_rx") c = i; print; next } { $1 = $c; print }' OFS=, \
  "$work/all.csv" | awk -F, 'NR == 1 { print; next } $1 + 0 > last + 0 { print; last = $1 }' >"$work/arrival.csv"
"$colibri" ident "$work/truth_ex.csv" --out "$work/truth.yaml" >/dev/null
"$colibri" ident "$work/imported.csv" --out "$work/imported.yaml" | grep '^fitted'
awk -F, 'NR > 1 { d = $c - $1; s += d; if (d > m) m = d; n++ } NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "t_rx") c = i }
  END { printf "arrival over the drone clock: mean %.2f ms, largest %.1f ms\n", 1e3 * s / n, 1e3 * m }' "$work/all.csv"
set +e
"$colibri" ident "$work/arrival.csv" --out "$work/arrival.yaml" >/dev/null 2>"$work/arrival.txt"
status=$?
set -e
echo "ident on the arrival times: exit $status${status:+ }$(tail -1 "$work/arrival.txt" | cut -c1-160)"
k() { sed -n 's/^ *\(K[1-8]\|delay_[a-z]*\): *\([-0-9.e+]*\).*/\1 \2/p' "$1"; }
if [ "$status" = 0 ]; then k "$work/arrival.yaml" >"$work/a.txt"; else k "$work/truth.yaml" | awk '{ print $1, "-" }' >"$work/a.txt"; fi
printf '%-10s %10s %10s %8s %10s %8s\n' "" "truth log" "capture" "diff %" "arrival" "diff %"
paste -d' ' <(k "$work/truth.yaml") <(k "$work/imported.yaml") "$work/a.txt" | awk '
  function pct(a, b) { return a == 0 ? 0 : 100 * (b - a) / a }
  { if ($6 == "-") printf "%-10s %10.4f %10.4f %8.2f %10s %8s\n", $1, $2, $4, pct($2, $4), "-", "-"
    else printf "%-10s %10.4f %10.4f %8.2f %10.4f %8.2f\n", $1, $2, $4, pct($2, $4), $6, pct($2, $6) }'
