// A binary glTF 2.0 file (.glb) of one skeleton's motion, written as its
// frames arrive: the rig of the BVH writer (io/bvh_writer.h: the 18 joints
// and the link joints under waist and chest, the same standing rest pose and
// offsets from the given bone lengths, the same swing-only local rotations),
// as an animated, skinned armature that Blender's glTF importer and three.js's
// GLTFLoader read.
//
// Axes and units: plcr's model frame (x the subject's left, y up, the subject
// facing +z; the joints given here in cm) is glTF's frame as it is (+Y up,
// right-handed, an asset's front facing +Z, its left +X): the axes map one to
// one, the lengths are divided by 100 (glTF's unit is the metre).
//
// The file (docs/formats.md, "track_<id>.glb"):
// - nodes 0 .. N-1: the rig's nodes in the BVH's order (parent first), named
//   as the BVH's joints, each with its rest offset as its translation (m);
//   node 0 (waist) is the scene's root.
// - skin 0: the N nodes as its joints (skeleton 0), inverseBindMatrices the
//   inverse rest transforms (translations only: the rest rotations are the
//   identity). Blender makes it an armature of N bones; three.js makes the
//   nodes Bones (a SkeletonHelper draws them).
// - with GltfWriteOptions::mesh only: node N, the skinned mesh 0, a box
//   along every bone (and along each leaf's End Site) weighted wholly to the
//   node whose rotation aims it (POSITION with min/max, NORMAL, JOINTS_0,
//   WEIGHTS_0, indices).
// - animation 0 (when there are frames): LINEAR samplers on one input (times
//   i * frame_time s, from 0 at the track's first frame, as the BVH), the
//   waist's translation (m) and the rotation of every node that aims a bone
//   (unit quaternions x y z w; the leaves keep the identity, as in the BVH);
//   the quaternions of a node keep one sign from frame to frame.
// - one buffer (the BIN chunk), one bufferView per accessor, every offset a
//   multiple of 4.
// A frame without a pose (not given, or with a non-finite joint) repeats the
// previous good frame, or the rest pose with the waist at the origin before
// any (as the BVH); they are counted in the summary.
#pragma once

#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>

namespace plcr {

struct GltfWriteOptions {
  double frame_time = 1.0 / 30;  // seconds per frame (the animation's times), > 0
  std::string name = "plcr";     // the scene's, skin's, mesh's and animation's name, not empty
  // A skinned mesh (a box per bone), for viewers that draw only meshes. Off
  // by default: Debian 12's Blender 3.4.1 cannot import any mesh with its
  // importer's default shading (its glTF add-on uses np.bool, which Debian's
  // numpy 1.24 no longer has); the armature imports without one.
  bool mesh = false;
  bool Check(std::string* error) const;
};

struct GltfWriteSummary {
  int64_t frames = 0;         // frames written
  int64_t filled_frames = 0;  // frames without a pose, written as the previous good frame
  int64_t rest_frames = 0;    // of those, frames before any good frame, written as the rest pose
};

class GltfAnimationSpool;

// The animation's values go to a temporary beside path (PartPath(path)) in
// blocks of 64 frames (memory does not grow with the frames); Close() writes
// the JSON, the rig's data and the animation atomically (AtomicFileWriter)
// and removes the temporary. Destroyed without Close(), nothing is left.
class GltfStreamWriter {
 public:
  // Throws OptionError for bad options, std::invalid_argument for bad bone
  // lengths (each finite and > 0, cm), OutputError naming path when its
  // temporary cannot be made.
  GltfStreamWriter(const std::string& path, const std::array<double, kNumBones>& bone_lengths,
                   const GltfWriteOptions& options);
  ~GltfStreamWriter();
  GltfStreamWriter(const GltfStreamWriter&) = delete;
  GltfStreamWriter& operator=(const GltfStreamWriter&) = delete;

  // Frame `index` (from the track's first frame, 0), joints in the model
  // frame (y up), cm; the indices skipped since the last one are frames
  // without a pose. index below the last one given, or the same again:
  // std::invalid_argument. Throws OutputError naming the path when the
  // temporary cannot be written.
  void Add(int64_t index, const JointPositions& joints_cm);
  int64_t frames() const;
  // The file, complete; throws OutputError naming the path (also when it
  // would pass glTF's 4 GiB).
  GltfWriteSummary Close();

 private:
  std::string path_;
  GltfWriteOptions options_;
  std::unique_ptr<GltfAnimationSpool> spool_;
  bool closed_ = false;
};

}  // namespace plcr
