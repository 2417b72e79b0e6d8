#!/usr/bin/env python3
"""Per-clip figures of a `plcr video` run: mean reprojection error (px and per
box height, the box being the median over frames and people of the detected
2D keypoints' vertical extent in the OpenPose folder) and bone-length variation
(per bone, the coefficient of variation of its 3D length over the frames,
averaged over bones). Usage: bench/clip_report.py OPENPOSE_DIR OUT_DIR [OUT_DIR...]"""
import csv, glob, json, math, statistics, sys
from collections import defaultdict

heights = []
for path in sorted(glob.glob(sys.argv[1] + "/*_keypoints.json")):
    for person in json.load(open(path))["people"]:
        k = person["pose_keypoints_2d"]
        ys = [k[i + 1] for i in range(0, len(k), 3) if k[i + 2] > 0]
        if len(ys) > 1:
            heights.append(max(ys) - min(ys))
box = statistics.median(heights)

BONES = [("waist", "spine"), ("spine", "chest"), ("chest", "neck"), ("neck", "head"), ("head", "head_top"),
         ("chest", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"), ("chest", "l_shoulder"),
         ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"), ("waist", "r_hip"), ("r_hip", "r_knee"),
         ("r_knee", "r_ankle"), ("waist", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_ankle")]

for out in sys.argv[2:]:
    summary = json.load(open(out + "/summary.json"))
    joints = defaultdict(dict)  # (track, frame) -> joint -> (x, y, z)
    for row in csv.DictReader(open(out + "/trajectories.csv")):
        if row["x"] in ("", "nan"):
            continue
        joints[(row["track"], row["frame"])][row["joint"]] = tuple(float(row[k]) for k in ("x", "y", "z"))
    cvs = []
    for a, b in BONES:
        lengths = [math.dist(j[a], j[b]) for j in joints.values() if a in j and b in j]
        if len(lengths) > 1 and statistics.mean(lengths) > 0:
            cvs.append(statistics.pstdev(lengths) / statistics.mean(lengths))
    for track, t in summary["tracks"].items():
        px = t["mean_reprojection_error_px"]
        print(f"{out}: track {track}: {t['frames']} frames, reprojection {px:.1f} px = {100 * px / box:.1f}% of the "
              f"{box:.0f} px box, "
              f"bone-length variation {100 * statistics.mean(cvs):.1f}% (mean over bones of std/mean)")
