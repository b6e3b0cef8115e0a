#!/usr/bin/env bash
# Runs every benchmark of docs/performance.md from a Release build: each on one core (taskset),
# except gain tuning's, which runs on every core as `colibri tune gains` does.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOLIBRI_BENCH=ON >/dev/null
cmake --build build/release -j "$(nproc)" >/dev/null
for b in build/release/bench/bench_*; do
  case "$b" in
    */bench_tuning) "$b" --benchmark_counters_tabular=true "$@" ;;
    *) taskset -c 0 "$b" --benchmark_counters_tabular=true "$@" ;;
  esac
done
