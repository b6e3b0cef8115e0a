#!/usr/bin/env bash
# Runs every benchmark of docs/performance.md on one core (taskset), from a Release build.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOLIBRI_BENCH=ON >/dev/null
cmake --build build/release -j "$(nproc)" >/dev/null
for b in build/release/bench/bench_*; do
  taskset -c 0 "$b" --benchmark_counters_tabular=true "$@"
done
