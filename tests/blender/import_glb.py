# Run by Blender (tests/blender/run_blender_test.sh):
#   blender --background --factory-startup --python import_glb.py -- TRACK.glb TRACK.bvh trajectories.csv
# Imports the glb with Blender's glTF importer and checks: one armature with
# the rig's 22 bones (the 18 plcr joints and the 4 link joints), an action
# over frames 0 .. N-1 (the scene's rate set to the file's, so frame i is
# the glb's key i), and at three frames every joint bone's head in world
# space: where the same run's BVH puts that joint (its forward kinematics
# here, cm -> m), and, against trajectories.csv, the waist where the CSV has
# it and every bone along the CSV's direction (the rig's bones have the
# model's lengths, the CSV's joints the reconstruction's, so only the
# directions agree). Axes: plcr's world frame is glTF's (y up); Blender
# turns it z up (Blender x, y, z = glTF x, -z, y). Prints PASS or
# FAIL: ... as its last line (Blender's own exit code does not say).
import csv
import json
import struct
import sys
import traceback

import bpy
from mathutils import Matrix, Vector

JOINTS = ["waist", "spine", "chest", "neck", "head", "head_top", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder",
          "l_elbow", "l_wrist", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle"]
LINKS = ["waist_to_l_hip", "waist_to_r_hip", "chest_to_l_shoulder", "chest_to_r_shoulder"]
BONES = [("waist", "spine"), ("spine", "chest"), ("chest", "neck"), ("neck", "head"), ("head", "head_top"),
         ("chest", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"), ("chest", "l_shoulder"),
         ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"), ("waist", "r_hip"), ("r_hip", "r_knee"),
         ("r_knee", "r_ankle"), ("waist", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_ankle")]
TOLERANCE_M = 1e-3
TOLERANCE_DEGREES = 0.5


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


def bvh_joints(path):
    """[{joint: (x, y, z)} per frame], cm, by the BVH's forward kinematics (channels applied in order)."""
    with open(path) as f:
        tokens = f.read().split()
    joints, stack, i = [], [], 1  # after HIERARCHY; joints: (name, parent, offset, channels)
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            joints.append([tokens[i + 1], stack[-1] if stack else -1, None, []])
            i += 2
        elif t == "End":  # End Site { OFFSET x y z }: 8 tokens
            i += 8
        elif t == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            joints[-1][2] = Vector([float(v) for v in tokens[i + 1:i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[-1][3] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        else:
            fail("%s: unexpected %s" % (path, t))
    frames = int(tokens[i + 2])
    values = [float(v) for v in tokens[i + 6:]]
    width = sum(len(j[3]) for j in joints)
    out = []
    for f in range(frames):
        row, k, world, positions = values[f * width:(f + 1) * width], 0, [], {}
        for name, parent, offset, channels in joints:
            local = Matrix.Translation(offset)
            for c in channels:
                if c.endswith("position"):
                    local = local @ Matrix.Translation(Vector([row[k] if c[0] == a else 0.0 for a in "XYZ"]))
                else:
                    local = local @ Matrix.Rotation(row[k] * 3.14159265358979 / 180, 4, c[0])
                k += 1
            world.append(local if parent < 0 else world[parent] @ local)
            positions[name] = world[-1].translation.copy()
        out.append(positions)
    return out


def blender_from_plcr(v):
    return Vector((v[0], -v[2], v[1]))


def main():
    glb, bvh, trajectories = sys.argv[sys.argv.index("--") + 1:][:3]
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
    bvh_frames = bvh_joints(bvh)
    if len(bvh_frames) != keys:
        fail("the BVH has %d frames, the glb %d keys" % (len(bvh_frames), keys))
    worst_m, worst_degrees = 0.0, 0.0
    for frame in (0, keys // 2, keys - 1):
        scene.frame_set(frame)
        head = {name: armature.matrix_world @ armature.pose.bones[name].head for name in JOINTS}
        for name in JOINTS:
            expected = blender_from_plcr(bvh_frames[frame][name] / 100)
            error = (head[name] - expected).length
            worst_m = max(worst_m, error)
            if error > TOLERANCE_M:
                fail("frame %d, %s: head at %s, the BVH has it at %s" % (frame, name, tuple(head[name]),
                                                                         tuple(expected)))
        waist = blender_from_plcr(joints[(first + frame, "waist")])
        if (head["waist"] - waist).length > TOLERANCE_M:
            fail("frame %d: waist at %s, trajectories.csv says %s" % (frame, tuple(head["waist"]), tuple(waist)))
        for parent, child in BONES:
            expected = blender_from_plcr(Vector(joints[(first + frame, child)]) - Vector(joints[(first + frame, parent)]))
            degrees = (head[child] - head[parent]).angle(expected) * 180 / 3.14159265358979
            worst_degrees = max(worst_degrees, degrees)
            if degrees > TOLERANCE_DEGREES:
                fail("frame %d, bone %s-%s: %.3f degrees off trajectories.csv's" % (frame, parent, child, degrees))
    print("INFO at 3 frames: worst head error %.6f m (against the BVH), worst bone direction %.4f degrees "
          "(against trajectories.csv)" % (worst_m, worst_degrees))
    print("PASS")


try:
    main()
except SystemExit:
    raise
except Exception:
    traceback.print_exc()
    fail("exception")
