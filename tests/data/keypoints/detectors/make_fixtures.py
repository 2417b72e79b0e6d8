#!/usr/bin/env python3
"""Writes the fixtures of this folder from the documented layouts (README.md).

One made-up standing person (pixels of a 640 x 480 image), written as each
detector lays its keypoints out. Run from this folder: python3 make_fixtures.py
"""
import json
import os

# COCO-17 order: nose, l/r eye, l/r ear, l/r shoulder, l/r elbow, l/r wrist, l/r hip, l/r knee, l/r ankle.
COCO17 = [(321, 108), (330, 100), (312, 100), (330, 115), (312, 115), (350, 152), (290, 150), (372, 208),
          (270, 210), (381, 259), (262, 262), (340, 271), (300, 270), (345, 352), (297, 350), (349, 431), (295, 430)]
W, H = 640, 480


def shifted(points, dx):
    return [(x + dx, y) for x, y in points]


def halpe26(dx=0):
    body = shifted(COCO17, dx)
    extra = [(321 + dx, 92), (320 + dx, 151), (320 + dx, 270.5),  # head, neck, hip
             (355 + dx, 440), (290 + dx, 440), (360 + dx, 438), (285 + dx, 438), (345 + dx, 436), (299 + dx, 436)]
    return body + extra


def triples(points, c=0.9):
    out = []
    for x, y in points:
        out += [x, y, c]
    return out


def write(path, value):
    with open(path, "w") as f:
        json.dump(value, f, indent=1)
        f.write("\n")


os.makedirs("halpe26_openpose", exist_ok=True)
for frame in range(2):  # RTMLib / Sports2D / Pose2Sim naming: <video>_<6 digits>.json
    write(f"halpe26_openpose/clip_{frame:06d}.json",
          {"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": triples(halpe26(frame)),
                                       "face_keypoints_2d": [], "hand_left_keypoints_2d": [],
                                       "hand_right_keypoints_2d": []}]})


def instance(points):
    return {"keypoints": [[x, y] for x, y in points], "keypoint_scores": [0.9] * len(points),
            "bbox": [[250, 80, 400, 450]], "bbox_score": 0.95}


# MMPose's video file (inferencer with pred_out_dir): [{"frame_id", "instances"}], HALPE_26.
write("mmpose_video.json", [{"frame_id": f, "instances": [instance(halpe26(f))]} for f in range(2)])
# MMPose's per-image files: COCO-WholeBody 133 (the body, then feet, face and hands made up).
os.makedirs("mmpose_images", exist_ok=True)
wholebody = COCO17 + [(300 + i % 40, 100 + i // 2) for i in range(116)]
write("mmpose_images/000001.json", [instance(wholebody)])

# Ultralytics YOLO pose labels: class cx cy w h, then x y visibility x 17, fractions of the image.
os.makedirs("yolo_labels", exist_ok=True)
for frame in (1, 2):  # video labels are numbered from 1
    kp = " ".join(f"{x / W:g} {y / H:g} 0.9" for x, y in shifted(COCO17, frame))
    with open(f"yolo_labels/clip_{frame}.txt", "w") as f:
        f.write(f"0 0.5 0.55 0.25 0.8 {kp}\n")

# MediaPipe Pose: 33 landmarks, fractions of the image.
def mediapipe33(points):
    p = dict(enumerate(points))
    lm = [(321, 108)] * 33  # nose and the points plcr does not use
    lm[2], lm[5], lm[7], lm[8] = p[1], p[2], p[3], p[4]
    for mp, coco in ((11, 5), (12, 6), (13, 7), (14, 8), (15, 9), (16, 10), (23, 11), (24, 12), (25, 13), (26, 14),
                     (27, 15), (28, 16)):
        lm[mp] = p[coco]
    return [{"x": x / W, "y": y / H, "z": -0.05, "visibility": 0.9} for x, y in lm]


write("mediapipe.json", [{"frame": 0, "pose_landmarks": [mediapipe33(COCO17)]},
                         {"frame": 1, "landmark": mediapipe33(shifted(COCO17, 1))}])
with open("mediapipe.csv", "w") as f:
    f.write("frame,person,landmark,x,y,z,visibility\n")
    for i, lm in enumerate(mediapipe33(COCO17)):
        f.write(f"0,0,{i},{lm['x']:.6f},{lm['y']:.6f},{lm['z']},{lm['visibility']}\n")
