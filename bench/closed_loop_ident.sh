#!/usr/bin/env bash
# A closed-loop mission identified from a capture (docs/ident.md): `colibri fly waypoints` against a
# real-time `colibri emulate` (the mark in view, fixes from its video), recorded with tcpdump on the
# loopback interface, imported and identified with no --axes. The mission moves in x, y and z and
# holds its heading: ident fits vx, vy and z and says why yaw is not identified. Needs root (or
# CAP_NET_RAW) for tcpdump.
# Usage: [PORT_BASE=27554] [SEED=1] bench/closed_loop_ident.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
params="$here/datasets/ardrone_model.yaml"
port=${PORT_BASE:-27554}
command -v tcpdump >/dev/null || { echo "closed_loop_ident.sh: needs tcpdump (apt-get install tcpdump)" >&2; exit 1; }
"$colibri" emulate --params "$params" --port-base "$port" --mission waypoints --seed "${SEED:-1}" --duration 75 \
  --truth "$work/truth.csv" >"$work/emu.txt" 2>&1 &
emu=$!
tcpdump -i lo -U -w "$work/cap.pcap" "udp and (port $port or port $((port + 2)))" 2>"$work/tcpdump.txt" &
dump=$!
sleep 1
"$colibri" fly waypoints --params "$params" --drone 127.0.0.1 --port-base "$port" --out "$work/fly.csv" | tail -2
sleep 1
kill -INT "$dump"
wait "$dump" || true
kill -INT "$emu"
wait "$emu" || true
"$colibri" import "$work/cap.pcap" --port-base "$port" --excitation-only --out "$work/imported.csv" | head -1
"$colibri" ident "$work/imported.csv" --out "$work/model.yaml" 2>&1 | grep -v '^fitted'
k() { sed -n 's/^ *\(K[1-8]\|delay_[a-z]*\): *\([-0-9.e+]*\).*/\1 \2/p' "$1"; }
printf '%-10s %10s %10s %8s\n' "" "shipped" "identified" "diff %"
paste -d' ' <(k "$params") <(k "$work/model.yaml") | awk '{ printf "%-10s %10.4f %10.4f %8.1f\n", $1, $2, $4, $2 == 0 ? 0 : 100 * ($4 - $2) / $2 }'
