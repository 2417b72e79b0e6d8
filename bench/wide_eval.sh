#!/bin/sh
# The evaluations of the wide prior (issue 12): which model, trained on which
# sets, on which test set. One `plcr eval` per row of docs/results.md; the
# tables go to bench/results/wide_<name>.{md,json}.
# Usage: bench/wide_eval.sh [NAME...]   (default: all; SHARED=../shared/data, MAX=poses per round)
set -eu
cd "$(dirname "$0")/.."
D="${SHARED:-../shared/data}"
plcr="${PLCR_BUILD:-build}/plcr"
max="${MAX:-1000}"          # loso: per round (4 Human3.6M subjects: 4 x max poses)
cross=$((max * 4))          # cross: one round, as many test poses as the four loso rounds
methods="${METHODS:-plcr_hybrid,sparse_hybrid}"
# How the bundled models are trained (README "Bundled models"): each round's model here the same way.
DEFAULT_TRAIN="--proportion-jitter 0.2 --max-depth 6 --max-bases 6"
RESEARCH_TRAIN="--skeleton-per-rig --pose-rate 10 --max-depth 8"
CMU_MAIN="--data $D/cmu-bvh/bvh --role main"
CMU_ALL="--data $D/cmu-bvh/bvh --data $D/cmu-bvh-wide/bvh"
H36M="$D/h36m-bvh/bvh"
run() {
  name="$1"; per_round="$2"; shift 2
  echo "== $name: plcr eval $* --noise 0 --methods $methods --max-poses-per-round $per_round" >&2
  "$plcr" eval "$@" --noise 0 --methods "$methods" --max-poses-per-round "$per_round" --quiet \
    --json "bench/results/wide_$name.json" --markdown "bench/results/wide_$name.md" >/dev/null
  grep -E '^\| (mean of categories|pooled) \| (rec_rate|pa_mpjpe_mm) ' "bench/results/wide_$name.md" >&2
}
names="${*:-h36m_from_cmu_main h36m_from_cmu_all h36m_loso_research h36m_loso_h36m_only cmu_main_from_h36m wide_loso_cmu_all wide_from_cmu_main}"
# h36m_from_cmu_main and wide_from_cmu_main: the data of the default before 2026-12-16 (CMU main, no jitter).
for n in $names; do
  case "$n" in
    # (b) Human3.6M tested with a model that never saw it: the old default's data, the new default's.
    h36m_from_cmu_main) run "$n" "$cross" --protocol cross $CMU_MAIN --test-data "$H36M" --skeleton-floor ;;
    h36m_from_cmu_all) run "$n" "$cross" --protocol cross $CMU_ALL $DEFAULT_TRAIN --test-data "$H36M" --skeleton-floor ;;
    # (a) Human3.6M leave-one-subject-out: the research model's data (CMU + the other three subjects), and Human3.6M alone.
    h36m_loso_research) run "$n" "$max" --protocol loso $CMU_ALL --data "$H36M" $RESEARCH_TRAIN --test-data "$H36M" ;;
    h36m_loso_h36m_only) run "$n" "$max" --protocol loso --data "$H36M" --test-data "$H36M" ;;
    # (b) the reverse: Human3.6M only, tested on the CMU main set.
    cmu_main_from_h36m) run "$n" "$cross" --protocol cross --data "$H36M" --test-data "$D/cmu-bvh/bvh" --test-role main ;;
    # (c) the wide CMU categories, leave-one-subject-out (dance, one subject: 4 folds of its trials).
    wide_loso_cmu_all) run "$n" "$max" --protocol loso $CMU_ALL $DEFAULT_TRAIN --test-data "$D/cmu-bvh-wide/bvh" ;;
    wide_from_cmu_main) run "$n" "$cross" --protocol cross $CMU_MAIN --test-data "$D/cmu-bvh-wide/bvh" ;;
    *) echo "unknown evaluation $n" >&2; exit 3 ;;
  esac
done
