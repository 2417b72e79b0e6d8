#!/usr/bin/env python3
"""Tracking a stream (online, stitching at birth) against tracking a file
(AssignTracks, then CleanTracks over the whole sequence), on the real
multi-person clip ../shared/data/realclips/alphapose-coco17.

Its COCO-17 results are written as OpenPose COCO-18 frames (the neck the
mid-shoulder when both are seen, the COCO-18 order; the same detections,
with their AlphaPose scores as confidences), once as an OpenPose folder (a
file: tracked whole) and once as JSON lines (`--keypoints -`: tracked as the
lines come); both through `plcr video --no-video --no-bvh --method plcr` (the
tracking does not depend on the method; plcr is the fast one). Prints each
run's summary.json tracking counts, with and without
--stream-track-delay (the online --min-track-frames).

    bench/stream_tracking.py [--plcr build/plcr]
"""
import argparse
import json
import os
import subprocess
import tempfile

CLIP = "../shared/data/realclips/alphapose-coco17/results.json"
# COCO-18 (OpenPose) order from the COCO-17 indices; 1 (neck) is made.
COCO18_FROM_17 = [0, None, 6, 8, 10, 5, 7, 9, 12, 14, 16, 11, 13, 15, 2, 1, 4, 3]


def coco18_frames(results):
    frames = {}
    for det in results:
        n = int(os.path.splitext(det["image_id"])[0])
        kp = det["keypoints"]
        pts = [(kp[3 * i], kp[3 * i + 1], kp[3 * i + 2]) for i in range(17)]
        out = []
        for src in COCO18_FROM_17:
            if src is None:
                (x1, y1, c1), (x2, y2, c2) = pts[5], pts[6]
                out += [(x1 + x2) / 2, (y1 + y2) / 2, min(c1, c2)] if c1 > 0 and c2 > 0 else [0, 0, 0]
            else:
                out += list(pts[src])
        frames.setdefault(n, []).append({"pose_keypoints_2d": out})
    return frames


def run(plcr, args, out, stdin=None):
    subprocess.run([plcr, "video"] + args + ["--no-video", "--no-bvh", "--method", "plcr", "--quiet", "--out", out],
                   check=True, stdin=stdin, capture_output=True)
    return json.load(open(os.path.join(out, "summary.json")))["tracking"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--plcr", default="build/plcr")
    a = p.parse_args()
    if not os.path.exists(CLIP):
        raise SystemExit(f"bench/stream_tracking.py: {CLIP} not found (the real clips are not in the repository)")
    frames = coco18_frames(json.load(open(CLIP)))
    first, last = min(frames), max(frames)
    with tempfile.TemporaryDirectory(prefix="plcr-stream-tracking-") as tmp:
        folder = os.path.join(tmp, "openpose")
        os.makedirs(folder)
        lines = os.path.join(tmp, "lines.jsonl")
        with open(lines, "w") as f:
            for n in range(first, last + 1):
                people = frames.get(n, [])
                with open(os.path.join(folder, f"clip_{n:012d}_keypoints.json"), "w") as g:
                    json.dump({"version": 1.3, "people": people}, g)
                f.write(json.dumps({"frame": n, "people": people}) + "\n")
        canvas = ["--canvas", "1920x1080"]
        rows = [("file (AssignTracks + CleanTracks)", run(a.plcr, ["--keypoints", folder] + canvas,
                                                          os.path.join(tmp, "file")))]
        for label, extra in (("stream, stitching at birth", []),
                             ("stream, stitching, --stream-track-delay 10", ["--stream-track-delay", "10"]),
                             ("stream, --track-stitch-gap 0 (no stitching)", ["--track-stitch-gap", "0"])):
            with open(lines) as stdin:
                rows.append((label, run(a.plcr, ["--keypoints", "-"] + canvas + extra,
                                        os.path.join(tmp, label.split(",")[0] + str(len(rows))), stdin)))
    print(f"alphapose-coco17 as COCO-18: frames {first}-{last}, "
          f"{sum(len(v) for v in frames.values())} detections")
    print("| tracking | births | deaths | stitched | tracks | dropped tracks (detections) |")
    print("|---|---|---|---|---|---|")
    for label, t in rows:
        print(f"| {label} | {t['births']} | {t['deaths']} | {t['stitched']} | {t['tracks']} | "
              f"{t['dropped_tracks']} ({t['dropped_detections']}) |")


if __name__ == "__main__":
    main()
