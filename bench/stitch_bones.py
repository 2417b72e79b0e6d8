#!/usr/bin/env python3
"""Can the 3D bone lengths of plcr's reconstructions tell two people apart?

The question behind stitching tracks "by position, scale and the 3D bone
lengths" (src/tracking/tracking.h CleanTracks): a track that ends and one that
starts later are joined when they look like the same person. Position and
scale are in the 2D cost; this measures whether the reconstructed bones would
add anything.

People of known, different proportions: CMU walking trials with the legs
and/or the arms of the BVH scaled by 0.9, 1.0 or 1.1 (9 bodies per trial).
Each is made into a clip by `plcr synth` (weak camera, OpenPose-like noise)
and reconstructed by `plcr video --frame view` with and without
`--track-body` (fitted bone scales). From the CSV, per frame, the body's
proportions: the mean thigh, shin, upper-arm and forearm lengths divided by
the torso (waist to neck). A stitch compares the median of a track's last 5
frames with the next one's first 5: here, the first and the last 5 frames of
one clip (the same person) against the last 5 of one body and the first 5 of
another (different people of the same trial and camera).

Prints, per variant, the distance (max over the four ratios, relative) of
same-person pairs and of different-person pairs, and the best threshold's
balanced error (a pair called "same" when below it; the mean of the two
error rates, 50% is chance) and the AUC (0.5 is chance).

    bench/stitch_bones.py [--plcr build/plcr] [--trials 02_01,07_01,08_01]
"""
import argparse
import csv
import itertools
import os
import re
import statistics
import subprocess
import tempfile

LEGS = ("rShin", "rFoot", "lShin", "lFoot")          # offsets = thigh, shin
ARMS = ("rForeArm", "rHand", "lForeArm", "lHand")    # offsets = upper arm, forearm


def scaled_bvh(src, dst, leg, arm):
    out, joint = [], None
    for line in open(src):
        m = re.match(r"\s*(ROOT|JOINT)\s+(\S+)", line)
        if m:
            joint = m.group(2)
        elif re.match(r"\s*End Site", line):
            joint = None
        m = re.match(r"(\s*OFFSET\s+)(\S+)\s+(\S+)\s+(\S+)", line)
        if m and joint and (joint in LEGS or joint in ARMS):
            k = leg if joint in LEGS else arm
            v = [float(m.group(i)) * k for i in (2, 3, 4)]
            line = f"{m.group(1)}{v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n"
        out.append(line)
    open(dst, "w").writelines(out)


def proportions(csv_path):
    """Per frame: (thigh, shin, upper arm, forearm) / torso, the two sides averaged."""
    frames = {}
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            if row["x"] == "nan":
                continue
            frames.setdefault(int(row["frame"]), {})[row["joint"]] = tuple(float(row[c]) for c in ("x", "y", "z"))

    def d(a, b):
        return sum((p - q) ** 2 for p, q in zip(a, b)) ** 0.5

    out = []
    for fr in sorted(frames):
        j = frames[fr]
        try:
            torso = d(j["waist"], j["neck"])
            bones = [(d(j["r_hip"], j["r_knee"]) + d(j["l_hip"], j["l_knee"])) / 2,
                     (d(j["r_knee"], j["r_ankle"]) + d(j["l_knee"], j["l_ankle"])) / 2,
                     (d(j["r_shoulder"], j["r_elbow"]) + d(j["l_shoulder"], j["l_elbow"])) / 2,
                     (d(j["r_elbow"], j["r_wrist"]) + d(j["l_elbow"], j["l_wrist"])) / 2]
        except KeyError:
            continue
        out.append([b / torso for b in bones])
    return out


def median_of(rows):
    return [statistics.median(r[i] for r in rows) for i in range(len(rows[0]))]


def distance(a, b):
    return max(abs(x - y) / ((x + y) / 2) for x, y in zip(a, b))


def balanced_error(same, diff):
    """The least (false "different" rate + false "same" rate) / 2 over thresholds: 50% is chance."""
    best = 0.5
    for t in sorted(same + diff):
        best = min(best, (sum(s > t for s in same) / len(same) + sum(x <= t for x in diff) / len(diff)) / 2)
    return best


def auc(same, diff):
    """P(a different-people pair is farther apart than a same-person pair): 0.5 is chance."""
    return sum((x > s) + 0.5 * (x == s) for s in same for x in diff) / (len(same) * len(diff))


def real_same_person(a):
    """The same distance on real detections of one person (a long track):
    windows of 5 (and 15) frames, 20 frames apart, every 10 frames."""
    for name, keypoints in (("raga-1person", "../shared/data/realclips/raga-1person/output_json"),
                            ("dgs-gebaerden", "../shared/data/realclips/dgs-gebaerden/output_json")):
        if not os.path.isdir(keypoints):
            print(f"{name}: {keypoints} not found, skipped")
            continue
        with tempfile.TemporaryDirectory(prefix="plcr-stitch-real-") as out:
            subprocess.run([a.plcr, "video", "--keypoints", keypoints, "--no-video", "--no-bvh", "--frame", "view",
                            "--quiet", "--out", out], check=True, capture_output=True)
            rows = proportions(os.path.join(out, "trajectories.csv"))
        for w in (5, 15):
            d = sorted(distance(median_of(rows[i:i + w]), median_of(rows[i + w + 20:i + 2 * w + 20]))
                       for i in range(0, len(rows) - 2 * w - 20, 10))
            print(f"{name}: same person, real detections, medians of {w} frames: median {statistics.median(d):.3f}, "
                  f"p90 {d[int(0.9 * len(d))]:.3f}, max {d[-1]:.3f} ({len(d)} window pairs, {len(rows)} frames)")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--plcr", default="build/plcr")
    p.add_argument("--data", default="../shared/data/cmu-bvh/bvh")
    p.add_argument("--trials", default="02_01,07_01,08_01")
    p.add_argument("--frames", type=int, default=60)
    p.add_argument("--real", action="store_true", help="also the same-person distances on the real clips")
    a = p.parse_args()
    if a.real:
        real_same_person(a)
    bodies = list(itertools.product((0.9, 1.0, 1.1), (0.9, 1.0, 1.1)))
    results = {}
    with tempfile.TemporaryDirectory(prefix="plcr-stitch-") as tmp:
        for trial in a.trials.split(","):
            for azimuth in (30, 90):
                for leg, arm in bodies:
                    name = f"{trial}_a{azimuth}_l{leg}_r{arm}"
                    bvh = os.path.join(tmp, name + ".bvh")
                    scaled_bvh(os.path.join(a.data, trial + ".bvh"), bvh, leg, arm)
                    clip = os.path.join(tmp, name)
                    subprocess.run([a.plcr, "synth", "--bvh", bvh, "--frames", str(a.frames), "--azimuth",
                                    str(azimuth), "--out", clip], check=True, capture_output=True)
                    for variant, extra in (("default", []), ("track-body", ["--track-body"])):
                        out = clip + "_" + variant
                        subprocess.run([a.plcr, "video", "--keypoints", os.path.join(clip, "openpose"), "--no-video",
                                        "--no-bvh", "--frame", "view", "--quiet", "--out", out] + extra,
                                       check=True, capture_output=True)
                        rows = proportions(os.path.join(out, "trajectories.csv"))
                        results[(variant, trial, azimuth, leg, arm)] = (median_of(rows[:5]), median_of(rows[-5:]))
    print(f"{len(bodies)} bodies (legs x arms scaled 0.9/1.0/1.1) x trials {a.trials} x azimuths 30, 90; "
          f"{a.frames} frames each")
    print("variant       same person: median / p90   different people: median / p10   balanced error   AUC")
    for variant in ("default", "track-body"):
        same, diff = [], []
        for (v, trial, az, leg, arm), (first, last) in results.items():
            if v != variant:
                continue
            same.append(distance(first, last))
            for (v2, t2, az2, leg2, arm2), (first2, _) in results.items():
                if v2 == variant and t2 == trial and az2 == az and (leg2, arm2) != (leg, arm):
                    diff.append(distance(last, first2))
        q = lambda xs, f: sorted(xs)[min(len(xs) - 1, int(f * len(xs)))]
        print(f"{variant:12s}  {statistics.median(same):.3f} / {q(same, 0.9):.3f}"
              f"                   {statistics.median(diff):.3f} / {q(diff, 0.1):.3f}"
              f"              {100 * balanced_error(same, diff):4.0f}%        {auc(same, diff):.2f}"
              f"   ({len(same)} + {len(diff)} pairs)")
        print(f"{'':12s}  different-people pairs a veto would catch: "
              + ", ".join(f"{100 * sum(x > t for x in diff) / len(diff):.0f}% above {t}" for t in (0.15, 0.2, 0.3, 0.37))
              + "; same-person pairs it would split: "
              + ", ".join(f"{100 * sum(x > t for x in same) / len(same):.0f}% above {t}" for t in (0.15, 0.2, 0.3, 0.37)))


if __name__ == "__main__":
    main()
