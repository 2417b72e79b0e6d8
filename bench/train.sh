#!/bin/sh
# Training benchmark: wall time, peak memory and tree shape of `plcr train` on
# the CMU main set at stride 4 and stride 1. Usage: bench/train.sh [DATA_DIR]
set -eu
cd "$(dirname "$0")/.."
data="${1:-../shared/data/cmu-bvh/bvh}"
plcr="${PLCR_BUILD:-build}/plcr"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
for stride in 4 1; do
  echo "== plcr train --data $data --role main --stride $stride"
  "$plcr" train --data "$data" --role main --stride "$stride" --out "$out/s$stride.plcr" --quiet |
    grep -E 'data|tree|per depth|time|memory'
done
