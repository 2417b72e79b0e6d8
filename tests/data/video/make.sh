#!/bin/sh
# How the video fixtures here were made (FFmpeg 5.1 of Debian 12; synthetic pictures only).
# The tests read the committed files; rerun this only to remake them.
set -eu
cd "$(dirname "$0")"
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT
# 64x48, 10 frames, a red 16x12 box in the top-left corner; display matrix "rotate=90"
# (ffmpeg shows it turned to 48x64 with the box bottom-left).
ffmpeg -v error -y -f lavfi -i "color=c=black:s=64x48:r=10:d=1,drawbox=x=0:y=0:w=16:h=12:color=red:t=fill" \
  -c:v libx264 -preset ultrafast -pix_fmt yuv420p "$t/plain.mp4"
ffmpeg -v error -y -i "$t/plain.mp4" -c copy -metadata:s:v:0 rotate=90 rotate90_64x48.mp4
# Variable frame rate: 30 frames, the first 15 at 1/30 s, then 1/10 s apart (0 ... 1.9 s).
ffmpeg -v error -y -f lavfi -i "testsrc=s=64x48:r=30:d=1" \
  -vf "setpts='if(lt(N,15),N/30/TB,(15+(N-15)*3)/30/TB)'" -vsync vfr \
  -c:v libx264 -preset ultrafast -pix_fmt yuv420p vfr_30frames.mp4
# A resolution change mid-stream: red 64x48 then blue 96x72, MPEG-2 in MPEG-TS, concatenated.
ffmpeg -v error -y -f lavfi -i "color=c=red:s=64x48:r=10:d=0.5" -c:v mpeg2video -q:v 2 -pix_fmt yuv420p "$t/a.ts"
ffmpeg -v error -y -f lavfi -i "color=c=blue:s=96x72:r=10:d=0.5" -c:v mpeg2video -q:v 2 -pix_fmt yuv420p \
  -output_ts_offset 0.5 "$t/b.ts"
cat "$t/a.ts" "$t/b.ts" > size_change_64x48_96x72.ts
