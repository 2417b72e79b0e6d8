"""plcr from Python: 3D human skeletons from 2D keypoints (docs/python.md).

    import plcr
    model = plcr.load_model("default")             # or "wide-research", or a .plcr file
    poses, cameras = model.lift(points)            # points (N, 18, 2) px -> poses (N, 18, 3) cm
    keypoints = plcr.read_keypoints("clip_json/")  # a detector's output, mapped to the 18 joints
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


def project(poses, cameras):
    """The 2D points (N, 18, 2) px of poses (N, 18, 3) through lift's weak-perspective cameras:
    scale * rotation[:2] @ joint + translation."""
    import numpy as np

    rotation = np.asarray(cameras["rotation"])[:, :2, :]
    projected = np.einsum("nij,nlj->nli", rotation, np.asarray(poses))
    return np.asarray(cameras["scale"])[:, None, None] * projected + np.asarray(cameras["translation"])[:, None, :]


__all__ = [
    "NUM_JOINTS", "JOINT_NAMES", "Error", "InputError", "OptionError", "OutputError", "Model",
    "bundled_model_dir", "load_model", "read_keypoints", "run_video", "project",
]
