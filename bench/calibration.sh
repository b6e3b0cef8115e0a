#!/usr/bin/env bash
# The simulator held against real AR.Drone 2.0 flights (docs/simulator.md, "Calibration"): imports
# the real hover flights and pulse runs of ../shared/fixtures/ardrone with the maps in
# datasets/maps, runs `colibri simulate calibrate` on them, and puts its table into
# docs/simulator.md between the calibration markers.
# Usage: [FIXTURES=dir] [SEEDS=1-5] [PARAMS=file] bench/calibration.sh [path/to/colibri]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
colibri=$(realpath "${1:-$here/build/release/apps/colibri}")
fixtures=${FIXTURES:-$here/../shared/fixtures/ardrone}
maps=$here/datasets/maps
[ -d "$fixtures/flights" ] && [ -d "$fixtures/pulses" ] || { echo "calibration: no real flights in $fixtures" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flight() {  # name, navdata map, truth map
  "$colibri" import "$fixtures/flights/$1_ardrone_navdata.csv" --map "$maps/$2" --truth "$fixtures/flights/$1_optitrack.csv" \
    --truth-map "$maps/$3" --align 10 --out "$work/$1.csv" >/dev/null
}
flight expData7_24_8 tudcor_navdata_mm.yaml tudcor_optitrack_7_24_8.yaml
flight expData10_29_25 tudcor_navdata_m.yaml tudcor_optitrack.yaml
pulses=()
for f in "$fixtures"/pulses/*.csv; do
  "$colibri" import "$f" --map "$maps/neroufv_pulse.yaml" --out "$work/$(basename "$f")" >/dev/null
  pulses+=("$work/$(basename "$f")")
done
"$colibri" simulate calibrate --hover "$work/expData7_24_8.csv" "$work/expData10_29_25.csv" --pulse "${pulses[@]}" \
  --seeds "${SEEDS:-1-5}" ${PARAMS:+--params "$PARAMS"} --markdown "$work/table.md"
doc=$here/docs/simulator.md
awk -v table="$work/table.md" '
  /<!-- calibration table: bench\/calibration.sh -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /<!-- end of calibration table -->/ { skip = 0 }
  !skip' "$doc" >"$work/doc.md"
mv "$work/doc.md" "$doc"
