#!/usr/bin/env bash
# Regenerates every file in datasets/ from the simulator and identification (see datasets/README.md).
# Usage: datasets/make.sh [path/to/colibri] [output directory, default datasets/]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
colibri=$(realpath "${1:-$here/../build/release/apps/colibri}")
out=${2:-$here}
cd "$out"
# Files that record their creation time record this one, so they regenerate byte for byte.
export SOURCE_DATE_EPOCH=1767225600  # 2026-01-01T00:00:00Z
"$colibri" simulate excite --plant ardrone --duration 90 --seed 1 --out excite_ardrone_seed1_90s.csv
"$colibri" simulate excite --plant ardrone --duration 60 --seed 2 --out excite_ardrone_seed2_60s.csv
"$colibri" simulate excite --plant ardrone --duration 120 --seed 3 --navdata-rate 15 --out excite_ardrone_demo15hz_seed3_120s.csv
# The ardrone plant's model as identification finds it: the parameter file the runtime flies.
"$colibri" ident excite_ardrone_seed1_90s.csv --validate excite_ardrone_seed2_60s.csv --out ardrone_model.yaml
