#!/usr/bin/env python3
"""Compares plcr video's world trajectories with a perspective plcr synth clip's truth.

usage: world_eval.py SYNTH_DIR VIDEO_OUT_DIR [label]

SYNTH_DIR holds truth_3d.csv and camera.json of `plcr synth --camera perspective`
(the clip's world: cm, y up, the floor at y = 0, the camera at (0, h, 0) looking
along -z, i.e. plcr's world frame when the estimate is right); VIDEO_OUT_DIR holds
trajectories.csv (long layout, --frame world: x_m, y_m, z_m) of `plcr video`.
Prints one Markdown row: the waist's trajectory error (RMS, cm; and of its depth
alone), the pose error (mean per-joint position error after aligning the waists,
cm), and the frames compared."""
import csv
import json
import math
import sys
from collections import defaultdict


def main():
    synth, out = sys.argv[1], sys.argv[2]
    label = sys.argv[3] if len(sys.argv) > 3 else out
    truth = defaultdict(dict)
    with open(f"{synth}/truth_3d.csv") as f:
        for row in csv.DictReader(f):
            truth[int(row["frame"])][row["joint"]] = [float(row[k]) / 100 for k in ("x", "y", "z")]
    est = defaultdict(dict)
    with open(f"{out}/trajectories.csv") as f:
        reader = csv.DictReader(f)
        if "x_m" not in reader.fieldnames:
            sys.exit(f"{out}/trajectories.csv: no x_m column (run plcr video with --frame world)")
        for row in reader:
            if row["x_m"] == "nan":
                continue
            est[(int(row["track"]), int(row["frame"]))][row["joint"]] = [float(row[k]) for k in ("x_m", "y_m", "z_m")]
    tracks = {t for t, _ in est}
    if not tracks:
        sys.exit("no reconstructed frames")
    # The longest track is the person.
    track = max(tracks, key=lambda t: sum(1 for k in est if k[0] == t))
    root2 = depth2 = height2 = 0.0
    pose_sum = 0.0
    joints = 0
    frames = 0
    for (t, frame), e in sorted(est.items()):
        if t != track or frame not in truth or "waist" not in e:
            continue
        g = truth[frame]
        d = [e["waist"][i] - g["waist"][i] for i in range(3)]
        root2 += sum(x * x for x in d)
        depth2 += d[2] * d[2]
        height2 += d[1] * d[1]
        for name, p in e.items():
            if name not in g:
                continue
            q = [p[i] - e["waist"][i] - (g[name][i] - g["waist"][i]) for i in range(3)]
            pose_sum += math.sqrt(sum(x * x for x in q))
            joints += 1
        frames += 1
    if frames == 0:
        sys.exit("no frame in common with the truth")
    print(f"| {label} | {100 * math.sqrt(root2 / frames):.1f} | {100 * math.sqrt(depth2 / frames):.1f} | "
          f"{100 * math.sqrt(height2 / frames):.1f} | {100 * pose_sum / max(joints, 1):.1f} | {frames} |")


if __name__ == "__main__":
    main()
