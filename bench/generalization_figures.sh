#!/usr/bin/env bash
# The generalization figures in docs/tuning.md: gains tuned on the circle and the waypoints (seeds
# 1-4, the ardrone plant, the default model error) flown on missions tuning never saw, the eight
# and datasets/missions/lissajous.yaml, against gains tuned on each of those missions itself and
# against the hand-set defaults; rendered images and the marker vision, seeds 11-15. Prints each
# mission's mean RMSE (reference - truth, after 5 s) per gain file, how much of the self-tuned
# gains' drop in x+y+z RMSE the circle-and-waypoints gains reach, and each axis against the
# defaults. About 6 min on 2 cores.
# Usage: bench/generalization_figures.sh [path/to/colibri] [extra tune gains flags...]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
params="$here/datasets/ardrone_model.yaml"
lissajous="$here/datasets/missions/lissajous.yaml"
tune() {  # missions out
  "$colibri" tune gains --params "$params" --plant ardrone --missions "$1" --out "$2" "${@:3}" 2>/dev/null |
    sed "s/; wrote .*//; s|^|tuned on $(basename "$1"): |"
}
tune circle,waypoints "$work/cw.yaml" "$@"
tune eight "$work/eight.yaml" "$@"
tune "$lissajous" "$work/lissajous.yaml" "$@"
rmse() {  # params mission: the mean RMSE row over seeds 11-15
  SEEDS="11 12 13 14 15" MISSIONS="$2" PARAMS="$1" "$here/bench/flight_figures.sh" "$colibri" |
    grep "^RMSE, reference - truth" | awk '{ print $(NF - 3), $(NF - 2), $(NF - 1), $NF }'
}
printf '%-40s %8s %8s %8s %9s\n' "RMSE after 5 s, seeds 11-15" "x (m)" "y (m)" "z (m)" "yaw (rad)"
for mission in eight "$lissajous"; do
  name=$(basename "$mission" .yaml)
  read -r dx dy dz dw < <(rmse "$params" "$mission")
  read -r cx cy cz cwy < <(rmse "$work/cw.yaml" "$mission")
  read -r sx sy sz sw < <(rmse "$work/$name.yaml" "$mission")
  printf '%-40s %8.4f %8.4f %8.4f %9.4f\n' "$name, default gains" "$dx" "$dy" "$dz" "$dw"
  printf '%-40s %8.4f %8.4f %8.4f %9.4f\n' "$name, tuned on circle and waypoints" "$cx" "$cy" "$cz" "$cwy"
  printf '%-40s %8.4f %8.4f %8.4f %9.4f\n' "$name, tuned on $name itself" "$sx" "$sy" "$sz" "$sw"
  awk -v n="$name" -v d="$dx $dy $dz $dw" -v c="$cx $cy $cz $cwy" -v s="$sx $sy $sz $sw" 'BEGIN {
    split(d, D, " "); split(c, C, " "); split(s, S, " ")
    dd = D[1] + D[2] + D[3]; dc = dd - (C[1] + C[2] + C[3]); ds = dd - (S[1] + S[2] + S[3])
    printf "%-40s x+y+z drop %.4f m against %.4f m tuned on itself: %.0f %%\n", n ", circle and waypoints", dc, ds, 100 * dc / ds
    printf "%-40s", n ", circle and waypoints vs default"
    for (i = 1; i <= 4; i++) printf " %+7.1f%%", 100 * (C[i] - D[i]) / D[i]
    printf "\n" }'
done
