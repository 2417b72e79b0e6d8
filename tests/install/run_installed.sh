#!/bin/sh
# cmake --install into a temporary prefix, then the installed plcr (away from
# the build tree, no PLCR_MODEL* variables) lifts the bundled sample's
# keypoints with the bundled default model and mapping. Usage:
#   run_installed.sh CMAKE BUILD_DIR SOURCE_DIR
set -eu
cmake=$1 build=$2 source=$3
prefix=$(mktemp -d "${TMPDIR:-/tmp}/plcr-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
"$cmake" --install "$build" --prefix "$prefix" >/dev/null
unset PLCR_MODEL PLCR_MODEL_DIR
test -f "$prefix/share/plcr/models/default.plcr"
cd "$prefix"
"$prefix/bin/plcr" model info default | grep -q "^model  *$prefix/share/plcr/models/default.plcr$"
# The bundled sample's BODY_25 keypoints: the default model and the bundled body25 mapping.
"$prefix/bin/plcr" video --keypoints "$source/samples/cmu_13_30/openpose" --no-video --out "$prefix/out" \
  --threads 1 --quiet
test -s "$prefix/out/trajectories.csv"
echo "installed plcr in $prefix ran with $prefix/share/plcr/models"
