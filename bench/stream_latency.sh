#!/bin/sh
# Latency of plcr video on a live keypoint stream: frame in (its JSON line
# written to stdin, at the sample's 30 fps) -> its CSV rows out (all 18 per
# person, flushed into the run's temporary trajectories.csv), median and
# p95, for one and five people (docs/results.md "Live streams").
#
#   bench/stream_latency.sh [FRAMES]   (default 300 frames = 10 s per run)
set -eu
cd "$(dirname "$0")/.."
frames=${1:-300}
for people in 1 5; do
  python3 bench/stream_feed.py latency build/plcr --people "$people" --frames "$frames" --fps 30
done
