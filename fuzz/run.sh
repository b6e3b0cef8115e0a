#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer + UndefinedBehaviorSanitizer) and runs
# each for SECONDS (default 60), seeded from the real captures in ../shared/fixtures/ardrone when
# they are there. A crash, a sanitizer report or a leak fails the run.
# Usage: fuzz/run.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
build=build/fuzz
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DCOLIBRI_FUZZ=ON -DCOLIBRI_TESTS=OFF -DCOLIBRI_BENCH=OFF >/dev/null
cmake --build "$build" -j "$(nproc)" --target fuzz_navdata fuzz_pave fuzz_at
fixtures=../shared/fixtures/ardrone
seed() {  # seed NAME FILES...: a fresh corpus directory for NAME with copies of FILES
  local dir="$build/corpus/$1"
  shift
  rm -rf "$dir"
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && cp "$f" "$dir/"; done
  echo "$dir"
}
if [ -d "$fixtures" ]; then
  navdata_seeds=("$fixtures"/navdata/*.bin)
  pave_seeds=("$fixtures"/video/node-ar-drone_pave68.bin "$fixtures"/video/uav-pilot_stream_bad_pave.bin)
else
  echo "fuzz/run.sh: no fixtures at $fixtures; fuzzing from empty corpora" >&2
  navdata_seeds=()
  pave_seeds=()
fi
at_dir=$(seed at)
printf 'AT*REF=1,290718208\rAT*PCMD=2,1,-1085485875,1056964608,0,1065353216\r' >"$at_dir/pcmd"
printf 'AT*CONFIG=3,"general:navdata_demo","FALSE"\rAT*CTRL=4,5,0\rAT*COMWDG=5\r' >"$at_dir/config"
run() {  # run NAME CORPUS [libFuzzer flags]
  local name=$1 corpus=$2
  shift 2
  echo "fuzz/run.sh: fuzz_$name for $seconds s" >&2
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/fuzz/fuzz_$name" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$build/fuzz_$name-" "$@" "$corpus"
}
run navdata "$(seed navdata "${navdata_seeds[@]}")" -max_len=4096
run pave "$(seed pave "${pave_seeds[@]}")" -max_len=131072
run at "$at_dir" -max_len=1024
