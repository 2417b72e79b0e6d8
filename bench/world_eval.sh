#!/usr/bin/env bash
# Trajectories in the room: plcr synth --camera perspective (CMU 02_01, a walk
# put on a path towards the camera from 8 to 2 m, and across it at 5 m; the
# camera 1.5 m above the floor, 8 degrees down, 60 degrees wide, 960x540),
# then plcr video --frame world with the synthetic camera's focal length, the
# depth from the weak-perspective scale only (--no-perspective) and refined
# by the pinhole fit (--perspective); bench/world_eval.py compares the
# CSV with the truth.  usage: bench/world_eval.sh [OUT_DIR]
set -euo pipefail
. "$(dirname "$0")/lib.sh"
bench_init world_eval /tmp/plcr-world-eval "${1:-}"
bvh="$root/../shared/data/cmu-bvh/bvh/02_01.bvh"
bench_require "$bvh" "the CMU data beside the checkout"
echo "| clip, depth from | waist RMS error cm | of it depth cm | of it height cm | pose error cm (waist aligned) | frames | camera height m (truth 1.5) |"
echo "|---|---|---|---|---|---|---|"
for path in towards across; do
  "$plcr" synth --bvh "$bvh" --camera perspective --path "$path" --frames 80 --azimuth 0 --width 960 --height 540 \
    --out "$out/synth_$path" >/dev/null
  focal=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['focal_px'])" "$out/synth_$path/camera.json")
  for perspective in false true; do
    "$plcr" video --keypoints "$out/synth_$path/openpose" --no-video --canvas 960x540 --fps 30 --focal-px "$focal" \
      --perspective="$perspective" --quiet --out "$out/video_${path}_$perspective" >/dev/null
    label="$path, $([ "$perspective" = true ] && echo "pinhole fit" || echo "weak scale")"
    row=$(python3 "$root/bench/world_eval.py" "$out/synth_$path" "$out/video_${path}_$perspective" "$label")
    height=$(python3 -c "import json,sys; print('%.2f' % json.load(open(sys.argv[1]))['coordinates']['camera_height_m'])" \
      "$out/video_${path}_$perspective/summary.json")
    echo "$row $height |"
  done
done
