# Run by Blender (tests/blender/run_blender_test.sh):
#   blender --background --factory-startup --python import_glb.py -- TRACK.glb trajectories.csv
# Imports the glb with Blender's glTF importer and checks: one armature with
# the rig's 22 bones (the 18 plcr joints and the 4 link joints), an action
# over frames 0 .. N-1 (the scene's rate set to the file's, so frame i is
# the glb's key i), and at three frames every joint bone's head in world
# space where the run's trajectories.csv has that joint (metres, plcr's
# world frame: glTF's +Y up is Blender's +Z, glTF's +Z is Blender's -Y).
# Prints PASS or FAIL: ... as its last line (Blender's own exit code does
# not say).
import csv
import json
import struct
import sys
import traceback

import bpy

JOINTS = ["waist", "spine", "chest", "neck", "head", "head_top", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder",
          "l_elbow", "l_wrist", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle"]
LINKS = ["waist_to_l_hip", "waist_to_r_hip", "chest_to_l_shoulder", "chest_to_r_shoulder"]
TOLERANCE_M = 1e-3


def fail(message):
    print("FAIL: " + message)
    sys.stdout.flush()
    sys.exit(1)


def glb_keys(path):
    """The number of keys and their rate, from the glb's own JSON."""
    with open(path, "rb") as f:
        data = f.read()
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2 or length != len(data):
        fail("%s: not a glTF 2.0 binary of its own length" % path)
    json_length, = struct.unpack_from("<I", data, 12)
    gltf = json.loads(data[20:20 + json_length])
    times = gltf["accessors"][gltf["animations"][0]["samplers"][0]["input"]]
    count = times["count"]
    return count, (count - 1) / times["max"][0]


def csv_joints(path):
    """{(frame, joint): (x, y, z)} of track 0, metres (plcr's world frame)."""
    joints = {}
    first = None
    with open(path) as f:
        for row in csv.DictReader(f):
            if row["track"] != "0":
                continue
            frame = int(row["frame"])
            first = frame if first is None else min(first, frame)
            joints[(frame, row["joint"])] = (float(row["x_m"]), float(row["y_m"]), float(row["z_m"]))
    return joints, first


def main():
    glb, trajectories = sys.argv[sys.argv.index("--") + 1:][:2]
    keys, rate = glb_keys(glb)
    scene = bpy.context.scene
    scene.render.fps = round(rate)
    scene.render.fps_base = round(rate) / rate
    bpy.ops.import_scene.gltf(filepath=glb)
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        fail("expected one armature, got %d (objects: %s)" % (len(armatures), [o.name for o in scene.objects]))
    armature = armatures[0]
    bones = sorted(b.name for b in armature.data.bones)
    if bones != sorted(JOINTS + LINKS):
        fail("bones %s, expected %s" % (bones, sorted(JOINTS + LINKS)))
    action = armature.animation_data.action if armature.animation_data else None
    if action is None:
        fail("the armature has no action")
    start, end = action.frame_range
    if abs(start) > 1e-6 or abs(end - (keys - 1)) > 1e-3:
        fail("action over frames %g .. %g, expected 0 .. %d" % (start, end, keys - 1))
    print("INFO armature %s, %d bones, action %s over frames %g .. %g" % (armature.name, len(bones), action.name,
                                                                           start, end))
    joints, first = csv_joints(trajectories)
    worst = 0.0
    for frame in (0, keys // 2, keys - 1):
        scene.frame_set(frame)
        for name in JOINTS:
            x, y, z = joints[(first + frame, name)]
            expected = (x, -z, y)  # glTF (= plcr) y up to Blender's z up
            head = armature.matrix_world @ armature.pose.bones[name].head
            error = max(abs(head[k] - expected[k]) for k in range(3))
            worst = max(worst, error)
            if error > TOLERANCE_M:
                fail("frame %d, %s: head at (%.4f, %.4f, %.4f), trajectories.csv says (%.4f, %.4f, %.4f)" %
                     (frame, name, head[0], head[1], head[2], expected[0], expected[1], expected[2]))
    print("INFO worst head error %.6f m over 3 frames x 18 joints" % worst)
    print("PASS")


try:
    main()
except SystemExit:
    raise
except Exception:
    traceback.print_exc()
    fail("exception")
