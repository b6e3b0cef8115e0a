# Sourced by the figure scripts in bench/: sets `here` (the checkout), `colibri` (the binary: the
# first argument, shifted off, or the release build's) and `work` (a directory removed on exit).
here=$(cd "$(dirname "${BASH_SOURCE[1]}")/.." && pwd)
colibri=$(realpath "${1:-$here/build/release/apps/colibri}")
shift || true
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
