#!/bin/sh
# plcr video --export glb on a short clip (the first 30 frames of the bundled
# sample), then Blender's own glTF importer on the track_0.glb
# (import_glb.py): an armature with the rig's bones, an action over the
# clip's frames, the bones' heads where the run's BVH has the joints, the
# waist and the bones' directions as in its trajectories.csv.
#
#   tests/blender/run_blender_test.sh PLCR_BINARY [SOURCE_DIR]
#
# Exit 0 passed, 1 failed, 77 skipped (no blender on the PATH:
# apt-get install blender; .ci/packages-tools). PLCR_BLENDER_KEEP=1 keeps
# the temp dir.
set -eu

plcr=${1:?usage: run_blender_test.sh PLCR_BINARY [SOURCE_DIR]}
command -v blender >/dev/null 2>&1 || { echo "SKIP: blender is not installed (apt-get install blender)" >&2; exit 77; }
src=${2:-$(cd "$(dirname "$0")/../.." && pwd)}

work=$(mktemp -d "${TMPDIR:-/tmp}/plcr-blender.XXXXXX")
[ "${PLCR_BLENDER_KEEP:-}" = 1 ] || trap 'rm -rf "$work"' EXIT
mkdir "$work/keypoints"
for f in $(ls "$src/samples/cmu_13_30/openpose" | sort | head -n 30); do
  cp "$src/samples/cmu_13_30/openpose/$f" "$work/keypoints/"
done
"$plcr" video -q --no-video --export bvh,glb --keypoints "$work/keypoints" --out "$work/out"
[ -f "$work/out/track_0.glb" ] || { echo "FAIL: no track_0.glb" >&2; exit 1; }
# Blender's exit code is 0 whatever the script does: the script's verdict is its last line.
blender --background --factory-startup --python "$src/tests/blender/import_glb.py" -- \
  "$work/out/track_0.glb" "$work/out/track_0.bvh" "$work/out/trajectories.csv" >"$work/blender.log" 2>&1 || true
if tail -n 5 "$work/blender.log" | grep -q '^PASS'; then
  grep -E '^(PASS|INFO)' "$work/blender.log"
  exit 0
fi
cat "$work/blender.log" >&2
exit 1
