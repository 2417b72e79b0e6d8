#!/bin/sh
# The figures of docs/batch.md: 20 synthetic clips (plcr synth, 300 frames,
# 640x480, from the 20 longest CMU main trials) through plcr batch sequentially
# and with --jobs 2; the cost of one task on a 1080p clip (/usr/bin/time -v).
# The Slurm array and the sharded eval have commands of their own in docs/batch.md.
#
#   bench/batch_bench.sh [WORK_DIR]   (default /tmp/plcr-batch-bench; needs ../shared/data/cmu-bvh)
set -eu
cd "$(dirname "$0")/.."
plcr=$(pwd)/build/plcr
data=$(pwd)/../shared/data/cmu-bvh
work=${1:-/tmp/plcr-batch-bench}
mkdir -p "$work"

# 20 clips: the 20 longest main trials (>= 1201 frames at 120 fps), 300 frames at 30 fps.
if [ ! -f "$work/clips.csv" ]; then
  printf 'keypoints,video,out\n' > "$work/clips.part"
  for trial in $(awk -F, 'NR > 1 && $2 == "main" { print $5, $4 }' "$data/manifest.csv" | sort -rn | head -n 20 | cut -d' ' -f2); do
    "$plcr" synth --bvh "$data/bvh/$trial.bvh" --out "$work/clips/$trial" --frames 300 >/dev/null 2>&1
    printf 'clips/%s/openpose,clips/%s/video.mp4,%s\n' "$trial" "$trial" "$trial" >> "$work/clips.part"
  done
  mv "$work/clips.part" "$work/clips.csv"
fi

rm -rf "$work/seq" "$work/par"
echo "== sequential (--jobs 1, 2 threads per clip)"
/usr/bin/time -f "wall %e s" "$plcr" batch --manifest "$work/clips.csv" --out "$work/seq" --jobs 1 --quiet
echo "== --jobs 2 (1 thread per clip)"
/usr/bin/time -f "wall %e s" "$plcr" batch --manifest "$work/clips.csv" --out "$work/par" --jobs 2 --quiet
same=0
for d in "$work"/seq/*/; do
  c=$(basename "$d")
  [ -f "$d/trajectories.csv" ] || continue
  cmp -s "$d/trajectories.csv" "$work/par/$c/trajectories.csv" && same=$((same + 1))
done
echo "trajectories.csv identical between the two runs: $same of 20"
echo "== resume: the same command again"
/usr/bin/time -f "wall %e s" "$plcr" batch --manifest "$work/clips.csv" --out "$work/par" --jobs 2 --quiet

# One task on a 1080p clip: 750 frames (25 s at 30 fps) of 13_31.
if [ ! -f "$work/hd/video.mp4" ]; then
  "$plcr" synth --bvh "$data/bvh/13_31.bvh" --out "$work/hd" --frames 750 --width 1920 --height 1080 >/dev/null 2>&1
fi
printf 'keypoints,video,out\nhd/openpose,hd/video.mp4,hd\n' > "$work/hd.csv"
for threads in 1 2; do
  rm -rf "$work/hd_out_$threads"
  echo "== one 1080p task, --cpus-per-task $threads (plcr batch --task-index 0 --threads-per-clip $threads)"
  /usr/bin/time -v "$plcr" batch --manifest "$work/hd.csv" --out "$work/hd_out_$threads" --task-index 0 \
    --threads-per-clip "$threads" --quiet 2>&1 | grep -E "Elapsed|Maximum resident|batch:"
  sed -n 's/^video: /  video: /p' "$work/hd_out_$threads/hd/log.txt"
done
