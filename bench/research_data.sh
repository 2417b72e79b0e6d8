#!/bin/sh
# The research model's data, chosen by measurement (issue 22, item 1): Human3.6M
# leave-one-subject-out (each round trains its own model on the other three
# subjects and the CMU sets at the rates given), the default method, noise 0
# and 0.05, the test poses at 10 Hz. One `plcr eval` per mix; the tables go to
# bench/results/research_<name>.{md,json}; the choice is the mix with the best
# mean over the four rounds (never one subject). Human3.6M's files are 10 Hz, so
# its weight is set by CMU's rate: 10 Hz gives CMU about a quarter of the poses.
# Usage: bench/research_data.sh [NAME...]   (default: all; SHARED=../shared/data, MAX=poses per round)
set -eu
cd "$(dirname "$0")/.."
D="${SHARED:-../shared/data}"
plcr="${PLCR_BUILD:-build}/plcr"
max="${MAX:-1000}"
H36M="$D/h36m-bvh/bvh"
cmu() { echo "--data $D/cmu-bvh/bvh@$1 --data $D/cmu-bvh-wide/bvh@$1"; }
run() {
  name="$1"; shift
  echo "== $name: plcr eval --protocol loso $* --test-data $H36M --skeleton-per-rig --pose-rate 10 --noise 0,0.05 --methods default --noise-methods default --max-poses-per-round $max" >&2
  start=$(date +%s)
  # shellcheck disable=SC2068
  "$plcr" eval --protocol loso $@ --test-data "$H36M" --skeleton-per-rig --pose-rate 10 --noise 0,0.05 --methods default --noise-methods default \
    --max-poses-per-round "$max" --quiet --json "bench/results/research_$name.json" \
    --markdown "bench/results/research_$name.md" >/dev/null
  echo "   $(( $(date +%s) - start )) s" >&2
  grep -E '^\| (mean of categories|pooled) \| (rec_rate|pa_mpjpe_mm) ' "bench/results/research_$name.md" >&2 || true
}
names="${*:-cmu10_h36m10 h36m10 cmu3_h36m10 cmu30_h36m10 cmu10_h36m10_subtrees cmu30_h36m10_subtrees cmu10_h36m10_subtrees_d8 cmu10_h36m10_d8 h36m10_d8}"
for n in $names; do
  case "$n" in
    cmu10_h36m10) run "$n" $(cmu 10) --data "$H36M@10" ;;   # the bundled wide-research's mix
    h36m10) run "$n" --data "$H36M@10" ;;
    cmu3_h36m10) run "$n" $(cmu 3.3333) --data "$H36M@10" ;;
    cmu30_h36m10) run "$n" $(cmu 30) --data "$H36M@10" ;;
    # Each rig's poses in a subtree of their own below the root.
    cmu10_h36m10_subtrees) run "$n" $(cmu 10) --data "$H36M@10" --subtree-per-rig ;;
    cmu30_h36m10_subtrees) run "$n" $(cmu 30) --data "$H36M@10" --subtree-per-rig ;;
    # ... one level deeper, so each rig's subtree is as deep as a tree of its own.
    cmu10_h36m10_subtrees_d8) run "$n" $(cmu 10) --data "$H36M@10" --subtree-per-rig --max-depth 8 ;;
    cmu10_h36m10_d8) run "$n" $(cmu 10) --data "$H36M@10" --max-depth 8 ;;
    h36m10_d8) run "$n" --data "$H36M@10" --max-depth 8 ;;
    *) echo "unknown mix $n" >&2; exit 3 ;;
  esac
done
