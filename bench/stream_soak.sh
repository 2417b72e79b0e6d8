#!/bin/sh
# The soak of a keypoint stream: FRAMES frames (default 100,000, the sample
# repeated) of OpenPose JSON lines through `plcr video --keypoints - --no-video`
# as fast as it takes them. Prints, every 10 s, the frames done, the rate over
# the interval and plcr's RSS (/proc/PID/status VmRSS); then whether every
# frame is in the CSV and the peak of the sampled RSS. BVH=0 adds --no-bvh
# (the BVH is streamed to a temporary file, so memory stays flat with it too). METHOD sets
# --method (default: default, about 80 frames/s on 2 busy cores; METHOD=plcr
# runs 100,000 frames in a few minutes: the stream, tracking, smoothing and
# writers are the same, only the per-pose solve is cheaper).
#
# ADVERSARIAL=1 feeds the adversarial stream instead (bench/stream_feed.py
# --adversarial: a one-joint detection and a new person in every line,
# jumping frame numbers) and prints, per interval, RSS, open files and the
# files in --out: all three stay flat (the tracks are capped, --max-tracks).
#
#   [BVH=0] [METHOD=plcr] [INTERVAL=10] [ADVERSARIAL=1] [PLCR=build/plcr] bench/stream_soak.sh [FRAMES]
set -eu
cd "$(dirname "$0")/.."
frames=${1:-100000}
bvh=""
[ "${BVH:-1}" = 0 ] && bvh=--no-bvh
adversarial=""
[ "${ADVERSARIAL:-0}" = 1 ] && adversarial=--adversarial
python3 bench/stream_feed.py soak "${PLCR:-build/plcr}" --frames "$frames" --method "${METHOD:-default}" \
  --interval "${INTERVAL:-10}" $bvh $adversarial
