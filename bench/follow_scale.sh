#!/bin/bash
# What following a folder costs per frame as the folder grows: for each N
# (default 3000 and 6000), N OpenPose files (frames 0 .. N-1, no people, so
# the reading is all that is timed) and the END file, read by
# `plcr video --follow` and, for comparison, as a plain folder. Prints the
# wall seconds of each. Before inotify (2026-12-18) the follower listed the
# whole folder at every poll: the seconds grew with N squared.
#
#   [PLCR=path/to/plcr] bench/follow_scale.sh [N ...]
set -eu
. "$(dirname "$0")/lib.sh"
plcr="${PLCR:-$plcr}"
bench_init follow_scale "$(mktemp -d /tmp/plcr-follow-scale-XXXXXX)" ""
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(3000 6000)
common=(--canvas 640x480 --no-video --no-bvh --frame view --idle-timeout 0 --quiet)
printf '%8s  %12s  %12s\n' files follow_s plain_s
for n in "${counts[@]}"; do
  dir="$out/op_$n"
  mkdir -p "$dir"
  python3 - "$dir" "$n" <<'PY'
import sys
d, n = sys.argv[1], int(sys.argv[2])
for i in range(n):
    with open(f"{d}/clip_{i:012d}_keypoints.json", "w") as f:
        f.write('{"version":1.3,"people":[]}\n')
open(f"{d}/END", "w").close()
PY
  start=$(date +%s.%N)
  "$plcr" video --keypoints "$dir" --follow --out "$out/follow_$n" "${common[@]}" >/dev/null
  mid=$(date +%s.%N)
  "$plcr" video --keypoints "$dir" --out "$out/plain_$n" "${common[@]}" >/dev/null
  end=$(date +%s.%N)
  printf '%8d  %12.2f  %12.2f\n' "$n" "$(echo "$mid - $start" | bc)" "$(echo "$end - $mid" | bc)"
done
rm -rf "$out"
