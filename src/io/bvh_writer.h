// A BVH file from the 18 plcr joints per frame (the reconstructed 3D poses).
//
// The hierarchy: the 18 joints with their plcr names, root "waist" with 6
// channels (Xposition Yposition Zposition Zrotation Xrotation Yrotation),
// every other joint 3 (Zrotation Xrotation Yrotation), degrees. The rest pose
// is a standing pose (not a T-pose): offsets along fixed rest directions
// (spine, chest, neck, head, head_top +y; shoulders -x (right) / +x (left)
// from the chest; arms hanging -y; hips (-+1, -0.5, 0)/|.| from the waist;
// legs -y), times the given bone lengths.
//
// A BVH joint's rotation aims the bones to its children, so a joint with
// several children could match only one of them when the pose is not rigid.
// Hence the waist and the chest carry their first child (spine, neck) and get
// one zero-offset link joint per extra child: "waist_to_r_hip",
// "waist_to_l_hip", "chest_to_r_shoulder", "chest_to_l_shoulder", each with 3
// rotation channels that aim that child's bone. Every one of the 17 bones then
// points exactly where the input's does (its length is the given bone length).
//
// Rotation convention: every joint's local rotation is the minimal (swing
// only, no twist) rotation that takes its child's rest direction onto the
// actual bone direction expressed in the parent's global frame (the waist's
// and the chest's own rotations aim the spine and the neck). The leaves
// (head_top, wrists, ankles) keep a zero local rotation: their End Site, at
// 10% of the bone length along the rest direction, continues the last bone.
// Because no twist is kept, the root rotation says nothing about the heading;
// the positions are right, the rotations are the least ones that get there.
//
// The root translation is the waist position of every frame (OFFSET 0 0 0).
#pragma once

#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace plcr {

struct BvhWriteOptions {
  double frame_time = 1.0 / 30;  // seconds per frame ("Frame Time:"), > 0
  bool Check(std::string* error) const;
};

struct BvhWriteSummary {
  int frames = 0;         // frames written
  int filled_frames = 0;  // frames with a non-finite value, written as the previous good frame
  int rest_frames = 0;    // of those, frames before any good frame, written as the rest pose
};

// joints_per_frame: the 18 joints per frame, model frame (y up), centimetres.
// A frame with any non-finite value (a failed reconstruction) is written as
// the previous good frame, or the rest pose with the waist at the origin when
// there is none yet; they are counted in *summary. bone_lengths: per bone
// (index child - 1) the length of its offset (the model's mean bone lengths),
// each finite and > 0. Throws OptionError for bad options, std::invalid_argument
// for bad bone lengths.
std::string FormatBvh(const std::vector<JointPositions>& joints_per_frame,
                      const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& options,
                      BvhWriteSummary* summary = nullptr);

// FormatBvh, written atomically (util/file.h AtomicFileWriter: temporary
// name, then rename) as it is made, without the whole text in memory. Throws
// OutputError naming the path when it cannot be written.
void WriteBvh(const std::string& path, const std::vector<JointPositions>& joints_per_frame,
              const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& options,
              BvhWriteSummary* summary = nullptr);

class BvhFormatter;

// A BVH written as its frames arrive (a track of a live stream): memory does
// not grow with the number of frames. Add() formats a frame's motion line
// (the frame given last is kept until the next index, so the same index again
// replaces it); the lines are kept up to about 16 KiB and then appended to a
// temporary file beside path (PartPath(path)), opened only for the append, so
// a thousand tracks do not hold a thousand open files. Close() writes the
// header (which counts the frames) and then the lines, atomically
// (AtomicFileWriter), and removes the temporary. Destroyed without Close()
// (an error, an exception), nothing is left. Writes what FormatBvh writes for
// the same frames, with the skipped indices as non-finite frames.
class BvhStreamWriter {
 public:
  // Throws OptionError for bad options, std::invalid_argument for bad bone
  // lengths (as FormatBvh), OutputError naming path when its temporary cannot
  // be made.
  BvhStreamWriter(const std::string& path, const std::array<double, kNumBones>& bone_lengths,
                  const BvhWriteOptions& options);
  ~BvhStreamWriter();
  BvhStreamWriter(const BvhStreamWriter&) = delete;
  BvhStreamWriter& operator=(const BvhStreamWriter&) = delete;

  // Frame `index` (from the track's first frame, 0): never less than the last
  // index given (std::invalid_argument); the indices skipped are missing
  // frames, written as a non-finite frame is (the previous good frame, or the
  // rest pose). Throws OutputError naming the path when the temporary cannot
  // be written.
  void Add(int64_t index, const JointPositions& joints);
  // Frames so far (the last index + 1).
  int64_t frames() const;
  // The file, complete; throws OutputError naming the path.
  BvhWriteSummary Close();

 private:
  static constexpr size_t kBufferBytes = size_t{16} << 10;
  void AppendToMotionFile(const char* mode);

  std::string path_, motion_path_;
  std::unique_ptr<BvhFormatter> formatter_;
  std::string motion_;  // lines not yet in the temporary
  JointPositions pending_;
  int64_t pending_index_ = -1;
  bool has_pending_ = false;
  bool closed_ = false;
};

// The rest direction (unit) of the bone that ends at joint child, as above.
Eigen::Vector3d BvhRestDirection(int child_joint);

}  // namespace plcr
