"""pytest of the Python module plcr (CTest: python.pytest; python/tests/run_pytest.sh).

The ground truth is the bundled sample samples/cmu_13_30 (made by plcr synth from CMU trial 13_30:
BODY_25 keypoints with 1.5 px noise, and truth_3d.csv: every joint in 3D and its projection u, v)
and the plcr executable's own output (PLCR_BINARY: plcr lift on the same points).
"""

import csv
import os
import subprocess

import numpy as np
import pytest

import plcr

SOURCE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SAMPLE = os.path.join(SOURCE, "samples", "cmu_13_30")
KEYPOINTS = os.path.join(SOURCE, "tests", "data", "keypoints")


@pytest.fixture(scope="module")
def model():
    return plcr.load_model("default")


@pytest.fixture(scope="module")
def sample():
    """The sample's keypoints as (150, 18, 2) points and (150, 18) confidences."""
    keypoints = plcr.read_keypoints(os.path.join(SAMPLE, "openpose"))
    frames, points, confidence = plcr.track_arrays(keypoints)
    assert list(frames) == list(range(150)) and points.shape == (150, 18, 2) and confidence.shape == (150, 18)
    np.testing.assert_array_equal(points[7], keypoints["frames"][7]["people"][0]["points"])
    return points, confidence


def truth():
    """truth_3d.csv: (frames, 18, 3) joints in cm (the scene's frame) and (frames, 18, 2) their projections."""
    with open(os.path.join(SAMPLE, "truth_3d.csv")) as f:
        rows = list(csv.DictReader(f))
    frames = max(int(r["frame"]) for r in rows) + 1
    joints, image = np.full((frames, 18, 3), np.nan), np.full((frames, 18, 2), np.nan)
    for r in rows:
        i, l = int(r["frame"]), plcr.JOINT_NAMES.index(r["joint"])
        joints[i, l] = [float(r["x"]), float(r["y"]), float(r["z"])]
        image[i, l] = [float(r["u"]), float(r["v"])]
    return joints, image


def procrustes_error(pose, reference):
    """Mean joint distance after the best similarity transform of pose onto reference."""
    a, b = pose - pose.mean(0), reference - reference.mean(0)
    u, s, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(u @ vt))
    s[-1] *= d
    u[:, -1] *= d
    rotation = u @ vt
    scale = s.sum() / (a * a).sum()
    return np.linalg.norm(scale * a @ rotation - b, axis=1).mean()


# ---- models ----


def test_bundled_models_are_found_by_name(model):
    assert model.name == "default"
    assert model.path.endswith(os.path.join("models", "default.plcr"))
    assert os.path.dirname(model.path) == plcr.bundled_model_dir()
    assert "CMU" in model.license
    assert len(model.id) == 16 and model.num_nodes > 1
    assert tuple(model.joint_names) == plcr.JOINT_NAMES and plcr.NUM_JOINTS == 18
    wide = plcr.load_model("wide-research")
    assert wide.name == "wide-research" and "RESEARCH ONLY" in wide.license and wide.id != model.id
    assert plcr.load_model(model.path).id == model.id  # a file by its path


def test_unknown_model_is_an_option_error_naming_the_bundled_ones():
    with pytest.raises(plcr.OptionError) as caught:
        plcr.load_model("nope")
    message = str(caught.value)
    assert message.startswith("model: 'nope' is neither a model file nor a bundled model")
    assert "default, wide-research" in message
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, plcr.Error)
    assert isinstance(caught.value, RuntimeError) and caught.value.where == "model"


def test_corrupt_model_is_an_input_error_naming_the_file(tmp_path):
    bad = tmp_path / "bad.plcr"
    bad.write_bytes(b"PLCRMODL" + b"\0" * 40)
    with pytest.raises(plcr.InputError) as caught:
        plcr.load_model(bad)  # os.PathLike
    assert str(bad) in str(caught.value) and caught.value.where.startswith(str(bad))
    assert not isinstance(caught.value, plcr.OptionError)


# ---- read_keypoints ----


def test_sample_keypoints_are_mapped_to_the_18_joints(sample):
    keypoints = plcr.read_keypoints(os.path.join(SAMPLE, "openpose"), format="openpose")
    assert (keypoints["format"], keypoints["layout"], keypoints["tracked"]) == ("openpose", "body25", False)
    assert [f["frame"] for f in keypoints["frames"]] == list(range(150))
    person = keypoints["frames"][0]["people"][0]
    assert person["points"].shape == (18, 2) and person["confidence"].shape == (18,) and person["track"] == -1
    points, confidence = sample
    _, image = truth()
    # Knees, ankles, elbows and wrists are BODY_25's own keypoints: the truth's projection plus the 1.5 px noise.
    limbs = [plcr.JOINT_NAMES.index(j) for j in ("r_knee", "l_knee", "r_ankle", "l_ankle", "r_elbow", "l_wrist")]
    seen = confidence[:, limbs] > 0
    distance = np.linalg.norm(points[:, limbs] - image[:150, limbs], axis=2)[seen]
    assert seen.mean() > 0.9 and np.median(distance) < 3 and distance.max() < 15
    # spine and chest: BODY_25 has no such keypoints
    assert np.all(confidence[:, [plcr.JOINT_NAMES.index("spine"), plcr.JOINT_NAMES.index("chest")]] == 0)


def test_fixtures_of_other_layouts():
    coco18 = plcr.read_keypoints(os.path.join(KEYPOINTS, "openpose_coco18"))
    assert coco18["layout"] == "coco18" and len(coco18["frames"]) > 0
    tracked = plcr.read_keypoints(os.path.join(KEYPOINTS, "coco17_tracked.json"))
    assert tracked["format"] == "coco" and tracked["layout"] == "coco17" and tracked["tracked"]
    tracks = {p["track"] for f in tracked["frames"] for p in f["people"]}
    assert tracks and min(tracks) >= 0
    track = max(tracks)
    frames, points, _ = plcr.track_arrays(tracked, track)
    seen = [f["frame"] for f in tracked["frames"] if any(p["track"] == track for p in f["people"])]
    assert list(frames) == seen and points.shape == (len(seen), 18, 2)


def test_read_errors_name_the_file_or_option(tmp_path):
    missing = str(tmp_path / "missing.json")
    with pytest.raises(plcr.InputError) as caught:
        plcr.read_keypoints(missing)
    assert missing in str(caught.value)
    truncated = tmp_path / "truncated.json"
    truncated.write_text('[{"image_id": 0, "category_id": 1, "keypoints": [1, 2')
    with pytest.raises(plcr.InputError, match="truncated.json"):
        plcr.read_keypoints(truncated, format="coco")
    with pytest.raises(plcr.OptionError, match="^format: expected auto, openpose"):
        plcr.read_keypoints(missing, format="bvh")
    with pytest.raises(plcr.OptionError, match="^layout: expected"):
        plcr.read_keypoints(missing, layout="body26")


# ---- lift ----


def test_lift_reprojects_onto_the_points_and_is_near_the_truth(model, sample):
    points, confidence = sample
    poses, cameras = model.lift(points, confidence)
    assert poses.shape == (150, 18, 3) and cameras["rotation"].shape == (150, 3, 3)
    assert cameras["scale"].shape == (150,) and cameras["translation"].shape == (150, 2)
    assert cameras["success"].all() and cameras["status"] == ["ok"] * 150
    # The reported error is the confidence-weighted RMS of the cameras' projection of the poses.
    residual = np.linalg.norm(plcr.project(poses, cameras) - points, axis=2)
    rms = np.sqrt((confidence * residual**2).sum(1) / confidence.sum(1))
    np.testing.assert_allclose(rms, cameras["reprojection_error"], rtol=1e-6)
    assert np.median(rms) < 20
    rotation = cameras["rotation"]
    identity = np.broadcast_to(np.eye(3), (150, 3, 3))
    np.testing.assert_allclose(rotation @ rotation.transpose(0, 2, 1), identity, atol=1e-9)
    # Model frame, cm: the waist at the origin; the shape near the truth's (the sample's subject is about 170 cm).
    np.testing.assert_allclose(poses[:, 0], 0, atol=1e-6)
    joints, _ = truth()
    errors = np.array([procrustes_error(poses[i], joints[i]) for i in range(150)])
    assert np.median(errors) < 8, np.median(errors)


def test_lift_equals_plcr_lift(model, sample, tmp_path):
    binary = os.environ.get("PLCR_BINARY")
    if not binary:
        pytest.skip("PLCR_BINARY (the plcr executable) not set")
    points, confidence = sample
    points, confidence = points[:40], confidence[:40]
    keypoints_csv = tmp_path / "2d.csv"
    with open(keypoints_csv, "w") as f:
        f.write("frame,track,joint,x,y,confidence\n")
        for i in range(len(points)):
            for l in range(18):
                if confidence[i, l] > 0:
                    x, y, c = points[i, l, 0], points[i, l, 1], confidence[i, l]
                    f.write(f"{i},0,{plcr.JOINT_NAMES[l]},{x!r},{y!r},{c!r}\n")
    for warm in (False, True):
        out = tmp_path / f"3d_{warm}.csv"
        warm_flag = f"--warm-start={str(warm).lower()}"
        subprocess.run([binary, "lift", "-i", str(keypoints_csv), "-o", str(out), "--quiet", warm_flag], check=True)
        with open(out) as f:
            rows = list(csv.DictReader(f))
        expected = np.array([[float(r["x"]), float(r["y"]), float(r["z"])] for r in rows]).reshape(40, 18, 3)
        poses, cameras = model.lift(points, confidence, warm_start=warm)
        np.testing.assert_allclose(poses, expected, atol=1e-4 + 1e-9)  # the CSV's 4 decimals
        reprojection = np.array([float(r["reprojection_error"]) for r in rows]).reshape(40, 18)[:, 0]
        np.testing.assert_allclose(cameras["reprojection_error"], reprojection, atol=1e-4 + 1e-9)
        assert list(cameras["anchor"]) == [int(r["anchor"]) for r in rows][::18]


def test_missing_joints_and_failed_frames(model, sample):
    points, confidence = sample
    points, confidence = points[:3].copy(), confidence[:3]
    points[1] = np.nan  # a frame with no joint: NaN = missing
    points[2, 6:] = np.nan  # too few left: waist, neck, head, head_top (BODY_25 has no spine or chest)
    poses, cameras = model.lift(points, confidence)
    assert cameras["status"] == ["ok", "too_few_joints", "too_few_joints"]
    assert list(cameras["success"]) == [True, False, False]
    assert np.isnan(poses[1:]).all() and np.isfinite(poses[0]).all() and np.isnan(cameras["scale"][1])


def test_lift_argument_errors(model, sample):
    points, confidence = sample
    with pytest.raises(ValueError, match=r"^points: expected shape \(N, 18, 2\), got \(150, 17, 2\)$"):
        model.lift(points[:, :17])
    with pytest.raises(ValueError, match=r"^points: expected shape \(N, 18, 2\), got \(18, 2\)$"):
        model.lift(points[0])
    expected = r"^confidence: expected shape \(150, 18\) as points \(150, 18, 2\), got \(149, 18\)$"
    with pytest.raises(ValueError, match=expected):
        model.lift(points, confidence[:149])
    with pytest.raises(TypeError, match="^points: expected a numeric array of shape"):
        model.lift([["a", "b"]])
    with pytest.raises(ValueError, match=r"confidence\[0, 3\] = -1"):
        bad = confidence.copy()
        bad[0, 3] = -1
        model.lift(points, bad)
    with pytest.raises(plcr.OptionError, match="^method: "):
        model.lift(points, method="nope")
    with pytest.raises(TypeError):
        model.lift(points, confidence, "default")  # method is keyword-only


# ---- run_video ----


def test_run_video_writes_the_outputs_and_returns_the_summary(tmp_path):
    out = tmp_path / "out"
    summary = plcr.run_video(os.path.join(SAMPLE, "openpose"), out, no_video=True, export="bvh,trc", threads=2, fps=30)
    assert summary["status"] == "complete"
    assert set(summary["outputs"]) == {"trajectories.csv", "summary.json", "track_0.bvh", "track_0.trc"}
    with open(out / "trajectories.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 150 * 18 and rows[0]["x_m"] != "nan"
    assert float(rows[-1]["time_s"]) == pytest.approx(149 / 30, abs=1e-3)
    assert (out / "track_0.trc").stat().st_size > 0 and not (out / "overlay.mp4").exists()
    import json

    assert json.loads((out / "summary.json").read_text())["status"] == "complete"


def test_run_video_errors(tmp_path):
    missing = str(tmp_path / "missing")
    with pytest.raises(plcr.InputError) as caught:
        plcr.run_video(missing, tmp_path / "out", no_video=True)
    assert missing in str(caught.value)
    with pytest.raises(plcr.OptionError, match="fps"):
        plcr.run_video(os.path.join(SAMPLE, "openpose"), tmp_path / "out", fps=-1)
    with pytest.raises(plcr.OptionError, match="^export: expected bvh, trc"):
        plcr.run_video(os.path.join(SAMPLE, "openpose"), tmp_path / "out", export="bvh,obj")
    with pytest.raises(TypeError):
        plcr.run_video(os.path.join(SAMPLE, "openpose"), tmp_path / "out", crf=20)  # not an option
    with pytest.raises(TypeError, match="^fps: expected frames per second or None, got 'fast'$"):
        plcr.run_video(os.path.join(SAMPLE, "openpose"), tmp_path / "out", fps="fast")
    with pytest.raises(TypeError, match="^export: expected"):
        plcr.run_video(os.path.join(SAMPLE, "openpose"), tmp_path / "out", export=[1])
    with pytest.raises(TypeError, match=r"^image_size: expected \(width, height\) in pixels, got 'x'$"):
        plcr.read_keypoints(os.path.join(SAMPLE, "openpose"), image_size="x")
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(plcr.OutputError) as caught:
        plcr.run_video(os.path.join(SAMPLE, "openpose"), blocker / "out", no_video=True)
    assert isinstance(caught.value, OSError) and str(blocker) in str(caught.value)
