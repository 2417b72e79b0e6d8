"""plcr from Python: 3D human skeletons from 2D keypoints (docs/python.md).

    import plcr
    model = plcr.load_model("default")             # or "wide-research", or a .plcr file
    keypoints = plcr.read_keypoints("clip_json/")  # a detector's output, mapped to the 18 joints
    frames, points, confidence = plcr.track_arrays(keypoints)
    poses, cameras = model.lift(points, confidence)  # (N, 18, 2) px -> poses (N, 18, 3) cm
    summary = plcr.run_video("clip_json/", "out/clip", video="clip.mp4", export="bvh,trc")

Errors are plcr.Error (a RuntimeError) and its subclasses InputError, OptionError (also a
ValueError) and OutputError (also an OSError), with the messages of the plcr command; `where`
names the file, line or option.
"""

from ._plcr import (  # noqa: F401
    NUM_JOINTS,
    Error,
    InputError,
    Model,
    OptionError,
    OutputError,
    bundled_model_dir,
    load_model,
    read_keypoints,
    run_video,
)

JOINT_NAMES = (
    "waist", "spine", "chest", "neck", "head", "head_top",
    "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
    "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
)


def track_arrays(keypoints, track=None):
    """One person of read_keypoints' result as arrays for Model.lift: (frames (N,), points (N, 18, 2),
    confidence (N, 18)) over the frames where it is seen: the detections of `track`, else the first
    person of each frame that has one (untracked inputs)."""
    import numpy as np

    frames, points, confidence = [], [], []
    for frame in keypoints["frames"]:
        people = [p for p in frame["people"] if track is None or p["track"] == track]
        if people:
            frames.append(frame["frame"])
            points.append(people[0]["points"])
            confidence.append(people[0]["confidence"])
    return (np.array(frames, dtype=int), np.array(points, dtype=float).reshape(-1, NUM_JOINTS, 2),
            np.array(confidence, dtype=float).reshape(-1, NUM_JOINTS))


def project(poses, cameras):
    """The 2D points (N, 18, 2) px of poses (N, 18, 3) through lift's weak-perspective cameras:
    scale * rotation[:2] @ joint + translation."""
    import numpy as np

    rotation = np.asarray(cameras["rotation"])[:, :2, :]
    projected = np.einsum("nij,nlj->nli", rotation, np.asarray(poses))
    return np.asarray(cameras["scale"])[:, None, None] * projected + np.asarray(cameras["translation"])[:, None, :]


__all__ = [
    "NUM_JOINTS", "JOINT_NAMES", "Error", "InputError", "OptionError", "OutputError", "Model",
    "bundled_model_dir", "load_model", "read_keypoints", "run_video", "track_arrays", "project",
]
