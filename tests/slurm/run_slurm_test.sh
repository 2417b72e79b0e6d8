#!/bin/sh
# plcr batch on a real Slurm: starts a one-node cluster on this machine
# (slurmctld + slurmd, a fresh state folder under a temp dir, auth/none, no
# accounting), submits the array job that `plcr batch --slurm-script` writes for
# a few small synthetic clips, cancels the task of the long clip mid-clip,
# submits the same script again (only that clip is redone), merges, and compares
# with a local `plcr batch` of the same clips: every trajectories.csv and BVH
# byte-identical, every summary.json equal but for its timing, the batch
# summaries equal but for the seconds. The daemons are stopped by their PID
# files at the end, also when the test fails.
#
#   tests/slurm/run_slurm_test.sh PLCR_BINARY [SOURCE_DIR]
#
# Exit 0 passed, 1 failed, 77 skipped (not root, or the Slurm packages missing:
# apt-get install slurmctld slurmd slurm-client; .ci/packages-slurm).
# PLCR_SLURM_CLIPS (default 4) short clips besides the long one;
# PLCR_SLURM_KEEP=1 keeps the temp dir; PLCR_SLURM_VIDEO_ARGS replaces the
# plcr video options of every clip (default --no-video); PLCR_SLURM_MANIFEST
# runs the clips of that manifest instead (no cancelled clip then: one
# submission; docs/batch.md measures 20 clips so).
set -eu

plcr=${1:?usage: run_slurm_test.sh PLCR_BINARY [SOURCE_DIR]}
src=${2:-$(cd "$(dirname "$0")/../.." && pwd)}
clips=${PLCR_SLURM_CLIPS:-4}
video_args=${PLCR_SLURM_VIDEO_ARGS---no-video}

skip() { echo "SKIP: $*" >&2; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root to start slurmctld and slurmd"
for tool in slurmctld slurmd sbatch squeue scancel sinfo scontrol; do
  command -v "$tool" >/dev/null 2>&1 || [ -x "/usr/sbin/$tool" ] || skip "$tool is not installed (apt-get install slurmctld slurmd slurm-client)"
done
PATH=$PATH:/usr/sbin

work=$(mktemp -d /tmp/plcr-slurm.XXXXXX)
conf=$work/slurm.conf
stop_daemons() {
  for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -s "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    kill "$pid" 2>/dev/null || true
    i=0
    while kill -0 "$pid" 2>/dev/null && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
    kill -9 "$pid" 2>/dev/null || true
  done
}
finish() {
  code=$?
  stop_daemons
  if [ $code -ne 0 ] && [ $code -ne 77 ]; then
    for log in "$work/slurmctld.log" "$work/slurmd.log"; do
      [ -f "$log" ] && { echo "--- tail of $log" >&2; tail -n 20 "$log" >&2; }
    done
  fi
  if [ "${PLCR_SLURM_KEEP:-0}" = 1 ]; then echo "kept $work" >&2; else rm -rf "$work"; fi
  exit $code
}
trap finish EXIT
trap 'exit 1' INT TERM HUP

fail() { echo "FAIL: $*" >&2; exit 1; }
elapsed() { echo $(( $(date +%s) - start )); }
start=$(date +%s)

# --- the cluster -------------------------------------------------------------
node=$(hostname -s)
port=$((20000 + $$ % 20000))
cpus=$(nproc)
mkdir -p "$work/state" "$work/spool"
cat > "$conf" <<EOF
ClusterName=plcrtest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/none
CredType=cred/none
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
KillWait=10
InactiveLimit=0
MinJobAge=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$conf"
slurmctld -c -f "$conf" >"$work/slurmctld.out" 2>&1 || skip "slurmctld did not start: $(tail -n 3 "$work/slurmctld.out" "$work/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
slurmd -f "$conf" >"$work/slurmd.out" 2>&1 || skip "slurmd did not start: $(tail -n 3 "$work/slurmd.out" "$work/slurmd.log" 2>/dev/null | tr '\n' ' ')"
i=0
until sinfo -h -N -o '%T' 2>/dev/null | grep -Eq '^idle'; do
  i=$((i + 1))
  [ $i -le 150 ] || skip "the node did not come up in 30 s: $(sinfo -h -N -o '%T %E' 2>&1 | tr '\n' ' ')"
  sleep 0.2
done
echo "slurm: one-node cluster '$node' ($cpus CPUs) up after $(elapsed) s"

# --- the clips ----------------------------------------------------------------
if [ -n "${PLCR_SLURM_MANIFEST:-}" ]; then
  manifest=$PLCR_SLURM_MANIFEST
  total=$(grep -cv '^[[:space:]]*\(#\|$\)' "$manifest")
  total=$((total - 1))
  cancel=""
else
manifest=$work/clips.csv
cancel=long
bvh=$src/tests/data/cmu_02_01_head.bvh
printf 'keypoints,video,out\n' > "$work/clips.csv"
n=0
while [ $n -lt "$clips" ]; do
  "$plcr" synth --bvh "$bvh" --out "$work/c$n" --frames 10 --start $((n % 6)) --seed $((n + 1)) >/dev/null 2>&1 ||
    fail "plcr synth failed"
  printf 'c%d/openpose,c%d/video.mp4,clip%02d\n' $n $n $n >> "$work/clips.csv"
  n=$((n + 1))
done
# A long clip (the bundled sample's 2D truth looped to 1200 frames), the one cancelled.
awk -F, 'NR == 1 { next } { n++; frame[n] = $1; row[n] = ",0," $3 "," $7 "," $8 ",1" } END {
  print "frame,track,joint,x,y,confidence"
  for (loop = 0; loop < 8; ++loop) for (i = 1; i <= n; ++i) print frame[i] + 150 * loop row[i]
}' "$src/samples/cmu_13_30/truth_3d.csv" > "$work/long.csv"
printf 'long.csv,,long\n' >> "$work/clips.csv"
total=$((clips + 1))
fi

# --- through Slurm -------------------------------------------------------------
# shellcheck disable=SC2086  # video_args: several options
# The array's folder has a blank and a '%' (sbatch splits #SBATCH lines at blanks and expands %x
# in --output): the script must quote and escape it.
array="$work/runs 100%x"
"$plcr" batch --manifest "$manifest" --out "$array" --slurm-script "$work/job.sh" \
  --cpus-per-task 1 --mem 200M --time 00:10:00 --array-limit "$cpus" -- $video_args || fail "--slurm-script failed"
grep -q "^#SBATCH --array=0-$((total - 1))%$cpus\$" "$work/job.sh" || fail "job.sh has no --array=0-$((total - 1))%$cpus"

wait_job() {  # job id, timeout in seconds
  j=0
  while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
    j=$((j + 1))
    [ $j -le $(($2 * 5)) ] || fail "job $1 still queued or running after $2 s: $(squeue -h -j "$1" 2>&1 | tr '\n' ' ')"
    sleep 0.2
  done
}
submitted=$(date +%s)
job=$(sbatch --parsable "$work/job.sh") || fail "sbatch failed"
job=${job%%;*}
echo "slurm: submitted array job $job ($total tasks)"
if [ -n "$cancel" ]; then
# Cancel the long clip's task once it is writing its outputs (its temporary
# trajectories.csv.tmp-<pid>: past start-up).
writing() { ls "$array/long/" 2>/dev/null | grep -q '^trajectories\.csv\.tmp-'; }
k=0
until writing || [ $k -gt 1200 ]; do sleep 0.05; k=$((k + 1)); done
writing || fail "the long clip never started writing"
sleep 1
scancel "${job}_$((total - 1))" || fail "scancel failed"
wait_job "$job" 300
first_seconds=$(( $(date +%s) - submitted ))
status=$(sed -n 's/^ *"status": "\(.*\)",*$/\1/p' "$array/long/summary.json" 2>/dev/null | head -n 1)
[ "$status" = interrupted ] || fail "the cancelled clip's summary.json says '$status', expected interrupted (batch.json: $(cat "$array/long/batch.json" 2>/dev/null))"
n=0
while [ $n -lt "$clips" ]; do
  c=$(printf clip%02d $n)
  grep -q '"status": "complete"' "$array/$c/summary.json" || fail "$c is not complete after the first submission"
  n=$((n + 1))
done
echo "slurm: first submission done in $first_seconds s; the long clip was cancelled mid-clip (summary.json: interrupted)"
ls -l --time-style=full-iso "$array"/clip*/trajectories.csv > "$work/before.txt"

# Submitted again: only the cancelled clip is redone.
submitted=$(date +%s)
job2=$(sbatch --parsable "$work/job.sh") || fail "sbatch failed"
job2=${job2%%;*}
wait_job "$job2" 300
echo "slurm: second submission (job $job2) done in $(( $(date +%s) - submitted )) s"
ls -l --time-style=full-iso "$array"/clip*/trajectories.csv > "$work/after.txt"
cmp -s "$work/before.txt" "$work/after.txt" || fail "the second submission rewrote finished clips: $(diff "$work/before.txt" "$work/after.txt")"
skipped=$(cat "$array"/slurm/"${job2}"_*.out | grep -c ': skipped (' || true)
[ "$skipped" -eq "$clips" ] || fail "the second submission skipped $skipped clips, expected $clips: $(cat "$array"/slurm/"${job2}"_*.out)"
else
  wait_job "$job" 900
  echo "slurm: the array job's $total tasks done in $(( $(date +%s) - submitted )) s after sbatch"
fi
"$plcr" batch --merge "$array" >/dev/null || fail "plcr batch --merge: not every clip complete: $(cat "$array/batch_summary.csv")"

# --- the same clips on this machine ------------------------------------------------
# shellcheck disable=SC2086
"$plcr" batch --manifest "$manifest" --out "$work/local" --jobs 2 --quiet -- $video_args >/dev/null ||
  fail "the local batch failed"

# --- equal ------------------------------------------------------------------------
without_timing() { sed '/"timing": {/,/}/d' "$1"; }
compared=0
for dir in "$work"/local/*/; do
  c=$(basename "$dir")
  [ -f "$dir/summary.json" ] || continue
  compared=$((compared + 1))
  for f in "$dir"*.csv "$dir"*.bvh; do
    cmp -s "$f" "$array/$c/$(basename "$f")" || fail "$c/$(basename "$f") differs between Slurm and local"
  done
  without_timing "$dir/summary.json" > "$work/a.json"
  without_timing "$array/$c/summary.json" > "$work/b.json"
  cmp -s "$work/a.json" "$work/b.json" || fail "$c/summary.json differs beyond its timing: $(diff "$work/a.json" "$work/b.json")"
done
[ "$compared" -eq "$total" ] || fail "compared $compared clip folders, expected $total"
cut -d, -f1-5 "$work/local/batch_summary.csv" > "$work/a.csv"
cut -d, -f1-5 "$array/batch_summary.csv" > "$work/b.csv"
cmp -s "$work/a.csv" "$work/b.csv" || fail "batch summaries differ: $(diff "$work/a.csv" "$work/b.csv")"
echo "slurm: $total clips through the array job equal the local batch (CSV and BVH byte-identical, summaries but for timings); $(elapsed) s in all"
echo "1 passed, 0 failed"
