#!/usr/bin/env bash
# colibri's one entry point on a fresh Debian 12 machine (as root):
#   ./run.sh demo   installs what is missing, builds (Release), runs the main job
#   ./run.sh test   installs what is missing, builds with warnings as errors, runs the whole test
#                   suite, then again under AddressSanitizer + UndefinedBehaviorSanitizer, then
#                   fuzzes the protocol decoders and file readers for 60 s each
# Safe to rerun: packages already installed are skipped, builds are incremental.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(build-essential cmake ninja-build pkg-config
          libeigen3-dev libceres-dev libnlopt-cxx-dev libopencv-dev libgtest-dev libgmock-dev
          libyaml-cpp-dev libcli11-dev libbenchmark-dev libssl-dev gnuplot-nox
          libavcodec-dev libavutil-dev libswscale-dev libpcap-dev libmatio-dev
          librosbag-storage-dev python3-rosbag clang libclang-rt-14-dev
          libcpp-httplib-dev nlohmann-json3-dev nodejs chromium)
JOBS=$(nproc)

log() { printf '[run.sh] %s\n' "$*" >&2; }

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    log "installing: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

# The live view's page dependencies from npm (view/web/package-lock.json): uPlot, which colibri
# serves from the build tree, and playwright-core, which drives Debian's Chromium in its test.
install_web() {
  if ! command -v npm >/dev/null; then
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends npm >/dev/null
  fi
  local stamp=view/web/node_modules/.package-lock.json
  if [ ! -f "$stamp" ] || [ view/web/package-lock.json -nt "$stamp" ]; then
    log "installing the live view's npm packages (view/web)"
    npm ci --prefix view/web --no-audit --no-fund >/dev/null
  fi
}

# configure DIR [cmake args...]
configure() {
  local dir=$1
  shift
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
}

build_release() {
  configure build/release -DCOLIBRI_WERROR=ON
  log "building build/release"
  cmake --build build/release -j "$JOBS"
}

case "${1:-}" in
  demo)
    shift
    install_packages
    install_web
    build_release
    exec build/release/apps/colibri demo "$@"
    ;;
  test)
    install_packages
    install_web
    build_release
    log "running the test suite (Release, warnings as errors)"
    ctest --test-dir build/release --output-on-failure -j "$JOBS"
    configure build/asan -DCOLIBRI_WERROR=ON -DCOLIBRI_SANITIZE=ON -DCOLIBRI_BENCH=OFF
    log "building build/asan (AddressSanitizer + UndefinedBehaviorSanitizer)"
    cmake --build build/asan -j "$JOBS"
    log "running the test suite under the sanitizers"
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir build/asan --output-on-failure -j "$JOBS" -LE no-sanitizer
    log "fuzzing the protocol decoders and file readers, 60 s each (clang, libFuzzer)"
    fuzz/run.sh 60
    log "all tests passed"
    ;;
  *)
    echo "usage: ./run.sh demo [demo flags] | ./run.sh test" >&2
    exit 2
    ;;
esac
