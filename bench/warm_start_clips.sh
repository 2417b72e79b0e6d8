#!/usr/bin/env bash
# plcr video on the real clips (../shared/data/realclips), every frame cold
# (--no-warm-start) vs the warm start (the default): frames reconstructed, the mean 2D
# reprojection error over them (summary.json, pixels) and the process's CPU
# time (user + sys, /usr/bin/time: less sensitive to other load than wall time).
# usage: bench/warm_start_clips.sh [OUT_DIR]
set -euo pipefail
. "$(dirname "$0")/lib.sh"
bench_init warm_start_clips /tmp/plcr-warm-clips "${1:-}"
clips="$root/../shared/data/realclips"
bench_require "$clips" "the real clips are not in the repository"
echo "| clip | start | frames reconstructed | mean reprojection px | CPU s |"
echo "|---|---|---|---|---|"
for clip in "raga:$clips/raga-1person/output_json" "dgs:$clips/dgs-gebaerden/output_json" \
            "alphapose:$clips/alphapose-coco17/results.json"; do
  name="${clip%%:*}" keypoints="${clip#*:}"
  for start in cold warm; do
    extra=""
    [ "$start" = cold ] && extra="--no-warm-start"
    /usr/bin/time -o "$out/${name}_$start.time" -f "%U %S" "$plcr" video --keypoints "$keypoints" \
      --out "$out/${name}_$start" --no-video --quiet $extra >/dev/null 2>&1
    cpu=$(awk '{print $1 + $2}' "$out/${name}_$start.time")
    python3 - "$out/${name}_$start/summary.json" "$name" "$start" "$cpu" <<'PY'
import json, sys
tracks = json.load(open(sys.argv[1]))["tracks"].values()
n = sum(t["frames"] - t["failed_frames"] for t in tracks)
e = sum((t.get("mean_reprojection_error_px") or 0) * (t["frames"] - t["failed_frames"]) for t in tracks) / max(n, 1)
print(f"| {sys.argv[2]} | {sys.argv[3]} | {n} | {e:.1f} | {float(sys.argv[4]):.2f} |")
PY
  done
done
