#!/usr/bin/env bash
# The robustness figures in docs/tuning.md: the default gains, gains tuned on the model alone
# (`tune gains --exact-model`) and gains tuned with its default model error, each flown by
# `colibri tune robustness` on the circle at every corner of K +-20 % and delays +-50 ms
# (the calibrated `ardrone` plant, seed 1, 60 s). About 3 min on 2 cores.
# Usage: bench/robustness_figures.sh [path/to/colibri]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
params="$here/datasets/ardrone_model.yaml"
"$colibri" tune gains --params "$params" --plant ardrone --exact-model --out "$work/exact.yaml" 2>/dev/null | sed 's/; wrote .*//; s/^/exact model: /'
"$colibri" tune gains --params "$params" --plant ardrone --out "$work/error.yaml" 2>/dev/null | sed 's/; wrote .*//; s/^/model error: /'
for gains in default exact error; do
  file="$work/$gains.yaml"
  [ "$gains" = default ] && file="$params"
  echo "== $gains gains"
  "$colibri" tune robustness --params "$file" || true
done
