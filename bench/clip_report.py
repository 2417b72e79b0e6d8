#!/usr/bin/env python3
"""Per-clip figures of a `plcr video` run: mean reprojection error (px and per
box height, the box being the median over frames and people of the detected
2D keypoints' vertical extent in the OpenPose folder) and bone-length variation
(per bone, the coefficient of variation of its 3D length over the frames,
averaged over bones). With many tracks, also one line over all of them (weighted by frames).
Usage: bench/clip_report.py OPENPOSE_DIR|COCO_RESULTS.json OUT_DIR [OUT_DIR...]"""
import csv, glob, json, math, statistics, sys
from collections import defaultdict

heights = []
def add_height(k):
    ys = [k[i + 1] for i in range(0, len(k), 3) if k[i + 2] > 0]
    if len(ys) > 1:
        heights.append(max(ys) - min(ys))
if sys.argv[1].endswith(".json"):  # a COCO results JSON (AlphaPose, MMPose)
    for result in json.load(open(sys.argv[1])):
        add_height(result["keypoints"])
else:
    for path in sorted(glob.glob(sys.argv[1] + "/*_keypoints.json")):
        for person in json.load(open(path))["people"]:
            add_height(person["pose_keypoints_2d"])
box = statistics.median(heights)

BONES = [("waist", "spine"), ("spine", "chest"), ("chest", "neck"), ("neck", "head"), ("head", "head_top"),
         ("chest", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"), ("chest", "l_shoulder"),
         ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"), ("waist", "r_hip"), ("r_hip", "r_knee"),
         ("r_knee", "r_ankle"), ("waist", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_ankle")]

for out in sys.argv[2:]:
    summary = json.load(open(out + "/summary.json"))
    joints = defaultdict(dict)  # (track, frame) -> joint -> (x, y, z)
    rows = csv.DictReader(open(out + "/trajectories.csv"))
    # --frame view: x,y,z (cm); world and camera: x_m,y_m,z_m (metres; the variation has no unit).
    axes = ("x", "y", "z") if "x" in rows.fieldnames else ("x_m", "y_m", "z_m")
    for row in rows:
        if row[axes[0]] in ("", "nan"):
            continue
        joints[(row["track"], row["frame"])][row["joint"]] = tuple(float(row[k]) for k in axes)
    cvs = []
    for a, b in BONES:
        lengths = [math.dist(j[a], j[b]) for j in joints.values() if a in j and b in j]
        if len(lengths) > 1 and statistics.mean(lengths) > 0:
            cvs.append(statistics.pstdev(lengths) / statistics.mean(lengths))
    tracks = summary["tracks"]
    if len(tracks) > 3:
        good = [(t["frames"] - t["failed_frames"], t["mean_reprojection_error_px"]) for t in tracks.values()
                if t["mean_reprojection_error_px"] is not None]
        n = sum(g for g, _ in good)
        px = sum(g * e for g, e in good) / n
        print(f"{out}: {len(tracks)} tracks, {n} detections: reprojection {px:.1f} px = {100 * px / box:.1f}% of the "
              f"{box:.0f} px box, bone-length variation {100 * statistics.mean(cvs):.1f}% (mean over bones of std/mean)")
        continue
    for track, t in tracks.items():
        px = t["mean_reprojection_error_px"]
        print(f"{out}: track {track}: {t['frames']} frames, reprojection {px:.1f} px = {100 * px / box:.1f}% of the "
              f"{box:.0f} px box, "
              f"bone-length variation {100 * statistics.mean(cvs):.1f}% (mean over bones of std/mean)")
