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
targets=(navdata pave at params mission log pcap import mat bag)
cmake --build "$build" -j "$(nproc)" --target "${targets[@]/#/fuzz_}" mat_seed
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
params_dir=$(seed params datasets/ardrone_model.yaml)
mission_dir=$(seed mission datasets/missions/*.yaml)
log_dir=$(seed log)
head -n 40 datasets/excite_ardrone_seed2_60s.csv >"$log_dir/excite_head.csv"
# A capture of one navdata datagram from the drone (192.168.1.1:5554 to 192.168.1.2:5554): a pcap
# header, a record, Ethernet, IPv4 and UDP, then a real packet when the fixtures are there.
pcap_dir=$(seed pcap)
payload="$build/corpus/payload.bin"
if [ ${#navdata_seeds[@]} -gt 0 ]; then head -c 3000 "${navdata_seeds[0]}" >"$payload"; else printf '\x88\x77\x66\x55' >"$payload"; fi
n=$(stat -c %s "$payload")
# The escapes of a number's bytes, for printf: 32 bits little-endian, 16 bits big-endian.
le32() { printf '%08x' "$1" | sed 's/\(..\)\(..\)\(..\)\(..\)/\\x\4\\x\3\\x\2\\x\1/'; }
be16() { printf '%04x' "$1" | sed 's/\(..\)\(..\)/\\x\1\\x\2/'; }
{
  printf '\xd4\xc3\xb2\xa1\x02\x00\x04\x00\x00\x00\x00\x00\x00\x00\x00\x00\xff\xff\x00\x00\x01\x00\x00\x00'
  printf "$(le32 1700000000)$(le32 0)$(le32 $((n + 42)))$(le32 $((n + 42)))"
  printf '\x00\x11\x22\x33\x44\x55\x66\x77\x88\x99\xaa\xbb\x08\x00'
  printf "\\x45\\x00$(be16 $((n + 28)))\\x00\\x00\\x40\\x00\\x40\\x11\\x00\\x00\\xc0\\xa8\\x01\\x01\\xc0\\xa8\\x01\\x02"
  printf "$(be16 5554)$(be16 5554)$(be16 $((n + 8)))\\x00\\x00"
  cat "$payload"
} >"$pcap_dir/navdata.pcap"
run() {  # run NAME CORPUS [libFuzzer flags]
  local name=$1 corpus=$2
  shift 2
  echo "fuzz/run.sh: fuzz_$name for $seconds s" >&2
  ASAN_OPTIONS=detect_leaks=1${ASAN_EXTRA:+:$ASAN_EXTRA} UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/fuzz/fuzz_$name" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$build/fuzz_$name-" "$@" "$corpus"
}
run navdata "$(seed navdata "${navdata_seeds[@]}")" -max_len=4096
run pave "$(seed pave "${pave_seeds[@]}")" -max_len=131072
run at "$at_dir" -max_len=1024
run params "$params_dir" -max_len=16384
run mission "$mission_dir" -max_len=4096
run log "$log_dir" -max_len=8192
run pcap "$pcap_dir" -max_len=4096
# Tables: the real pulse runs' heads under the shipped map, and a map with its table.
import_dir=$(seed import)
if [ -d "$fixtures/pulses" ]; then for f in "$fixtures"/pulses/*.csv; do head -n 30 "$f" >"$import_dir/$(basename "$f")"; done; fi
printf 'schema: colibri-map/1\ntime: {column: ms, scale: 0.001}\ncolumns:\n  vx: {column: a}\n  vy: {derivative: vx, window: 0.1}\n  z: {column: h, offset: 0.1}\n  roll: {constant: 0}\n  pitch: {constant: 0}\n  yaw: {column: a}\n%%%%\nms,a,h\n0,0.1,1\n20,0.2,1.1\n40,0.1,1.2\n' >"$import_dir/map_and_table"
run import "$import_dir" -max_len=8192
# MATLAB files, from a v5 seed (a v7.3 file is HDF5, read by libhdf5 behind matio). matio sizes
# its buffers by the file's own headers: a 4 KB file can ask for 8 GB, which a real machine's
# overcommit grants lazily and matio then gives back with an error. Here an allocation over 1 GB
# fails instead, as under `ulimit -v`, so that the fuzzer looks for what goes wrong after it. A
# fixed seed and count of runs (those checked clean against Debian's matio 1.5.23): what would
# find a bug in matio itself is then a change in colibri, not the draw of a run.
mat_dir=$(seed mat)
"$build/fuzz/mat_seed" "$mat_dir/seed_v5.mat" 5
ASAN_EXTRA=allocator_may_return_null=1:max_allocation_size_mb=1024 run mat "$mat_dir" -max_len=4096 -malloc_limit_mb=2048 -seed=1 -runs=6000
# ROS bags, by hand only (FUZZ_BAG=1): rosbag_storage 1.15 reads a chunk's index offsets and the
# records inside a chunk without bounds, and a damaged bag crashes it within a few hundred runs
# (docs/formats.md). colibri checks the top-level records' lengths before it; what lies inside a
# chunk it cannot check without decompressing it as rosbag_storage does.
if [ -n "${FUZZ_BAG:-}" ]; then
  bag_dir=$(seed bag)
  /usr/bin/python3 tests/write_ardrone_bag.py "$bag_dir/navdata.bag" 0.1 200
  ASAN_EXTRA=allocator_may_return_null=1:max_allocation_size_mb=1024 run bag "$bag_dir" -max_len=16384 -malloc_limit_mb=2048
fi
