#!/usr/bin/env bash
# Detector keypoint mappings, measured on the real clips of ../shared/data/realclips (which stay
# out of the repository): reprojection error per box height and bone-length variation per clip,
# without a mapping, with a mapping learnt on the OTHER clip(s) of the layout (held out), and with
# the bundled mapping (learnt on every clip of the layout, so in-sample).
#   BODY_25: raga-1person and dgs-gebaerden, each tested with the mapping of the other.
#   COCO-17: alphapose-coco17, split by frame into halves a and b, each tested with the other's.
# Usage: bench/mapping_eval.sh [OUT_DIR]   (default /tmp/plcr-mapping-eval; about 3 minutes)
set -euo pipefail
. "$(dirname "$0")/lib.sh"
bench_init mapping_eval /tmp/plcr-mapping-eval "${1:-}"
clips="$root/../shared/data/realclips"
bench_require "$clips" "the real clips are not in the repository"
python3 - "$clips/alphapose-coco17/results.json" "$out" <<'PY'
import json, sys
results = json.load(open(sys.argv[1]))
ids = sorted({r["image_id"] for r in results}, key=lambda x: (len(str(x)), str(x)))
first = set(ids[: len(ids) // 2])
json.dump([r for r in results if r["image_id"] in first], open(sys.argv[2] + "/ap_a.json", "w"))
json.dump([r for r in results if r["image_id"] not in first], open(sys.argv[2] + "/ap_b.json", "w"))
PY
raga="$clips/raga-1person/output_json"; dgs="$clips/dgs-gebaerden/output_json"
"$plcr" mapping -q -k "$raga" --out "$out/map_raga.json" >/dev/null
"$plcr" mapping -q -k "$dgs" --out "$out/map_dgs.json" >/dev/null
"$plcr" mapping -q -k "$out/ap_a.json" --out "$out/map_ap_a.json" >/dev/null
"$plcr" mapping -q -k "$out/ap_b.json" --out "$out/map_ap_b.json" >/dev/null
run() {  # name keypoints mapping
  # --frame view: the reconstruction's own bones (cm), as these figures were first measured.
  "$plcr" video -q --no-video --frame view -k "$2" --mapping "$3" --out "$out/v_$1" >/dev/null
  python3 "$root/bench/clip_report.py" "$2" "$out/v_$1"
}
for m in none "$out/map_dgs.json" auto; do run "raga_$(basename "$m" .json)" "$raga" "$m"; done
for m in none "$out/map_raga.json" auto; do run "dgs_$(basename "$m" .json)" "$dgs" "$m"; done
for m in none "$out/map_ap_b.json"; do run "ap_a_$(basename "$m" .json)" "$out/ap_a.json" "$m"; done
for m in none "$out/map_ap_a.json"; do run "ap_b_$(basename "$m" .json)" "$out/ap_b.json" "$m"; done
for m in none auto; do run "alphapose_$m" "$clips/alphapose-coco17/results.json" "$m"; done
