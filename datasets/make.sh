#!/usr/bin/env bash
# Regenerates every flight in datasets/ from the simulator (see datasets/README.md).
# Usage: datasets/make.sh [path/to/colibri] [output directory, default datasets/]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
colibri=$(realpath "${1:-$here/../build/release/apps/colibri}")
out=${2:-$here}
cd "$out"
"$colibri" simulate excite --plant ardrone --duration 90 --seed 1 --out excite_ardrone_seed1_90s.csv
"$colibri" simulate excite --plant ardrone --duration 60 --seed 2 --out excite_ardrone_seed2_60s.csv
"$colibri" simulate excite --plant ardrone --duration 120 --seed 3 --navdata-rate 15 --out excite_ardrone_demo15hz_seed3_120s.csv
