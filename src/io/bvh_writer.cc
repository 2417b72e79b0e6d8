// BVH writer: hierarchy with link joints, swing-only rotations, Euler ZXY.
// See bvh_writer.h for the skeleton and the rotation convention; the rig and
// the local rotations are internal/rig.h's (shared with the glTF writer).
#include "io/bvh_writer.h"

#include "internal/rig.h"
#include "internal/spool.h"

#include "util/error.h"
#include "util/file.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <cmath>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <stdexcept>

namespace plcr {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// Angles (degrees) of r = Rz(z) * Rx(x) * Ry(y): the order the channels are
// listed in and applied by BVH readers (ours: r = r * R(channel) in order).
Eigen::Vector3d EulerZXY(const Eigen::Matrix3d& r) {
  // Rz(a) Rx(b) Ry(c): third row = (-cos b sin c, sin b, cos b cos c),
  // middle column = (-sin a cos b, cos a cos b, sin b).
  const double b = std::atan2(r(2, 1), std::hypot(r(2, 0), r(2, 2)));
  const double a = std::hypot(r(0, 1), r(1, 1)) > 1e-12 ? std::atan2(-r(0, 1), r(1, 1)) : 0.0;
  // c from the residual Ry(c) = (Rz(a) Rx(b))^T r, which stays consistent
  // near gimbal lock (cos b ~ 0) where a and c are not separable.
  const Eigen::Matrix3d zx =
      (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d m = zx.transpose() * r;
  const double c = std::atan2(m(0, 2), m(0, 0));
  return Eigen::Vector3d(a, b, c) * kRadToDeg;
}

void Indent(std::string* out, int depth) { out->append(static_cast<size_t>(2 * depth), ' '); }

// Rounds what would print as "-0.000000" to a plain zero.
double Clean(double v) { return std::abs(v) < 5e-7 ? 0.0 : v; }

void AppendVector(std::string* out, const Eigen::Vector3d& v) {
  fmt::format_to(std::back_inserter(*out), "{:.6f} {:.6f} {:.6f}", Clean(v.x()), Clean(v.y()), Clean(v.z()));
}

void WriteHierarchy(const std::vector<RigNode>& nodes, std::string* out) {
  out->append("HIERARCHY\n");
  std::vector<int> open;  // stack of nodes whose '}' is pending
  for (size_t i = 0; i < nodes.size(); ++i) {
    const RigNode& n = nodes[i];
    // Close the joints that are not ancestors of this one.
    while (!open.empty() && open.back() != n.parent) {
      Indent(out, nodes[open.back()].depth);
      out->append("}\n");
      open.pop_back();
    }
    Indent(out, n.depth);
    out->append(n.parent < 0 ? "ROOT " : "JOINT ");
    out->append(n.name);
    out->append("\n");
    Indent(out, n.depth);
    out->append("{\n");
    Indent(out, n.depth + 1);
    out->append("OFFSET ");
    AppendVector(out, n.offset);
    out->append("\n");
    Indent(out, n.depth + 1);
    out->append(n.parent < 0 ? "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                             : "CHANNELS 3 Zrotation Xrotation Yrotation\n");
    if (n.leaf) {
      Indent(out, n.depth + 1);
      out->append("End Site\n");
      Indent(out, n.depth + 1);
      out->append("{\n");
      Indent(out, n.depth + 2);
      out->append("OFFSET ");
      AppendVector(out, n.end_site);
      out->append("\n");
      Indent(out, n.depth + 1);
      out->append("}\n");
    }
    open.push_back(static_cast<int>(i));
  }
  while (!open.empty()) {
    Indent(out, nodes[open.back()].depth);
    out->append("}\n");
    open.pop_back();
  }
}

// One frame's channel values (root position, then per node Z X Y degrees).
void PoseChannels(const std::vector<RigNode>& nodes, const JointPositions& joints, std::vector<Eigen::Matrix3d>* local,
                  std::vector<double>* row) {
  row->clear();
  RigLocalRotations(nodes, joints, local);
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].parent < 0) {
      row->push_back(joints(0, kWaist));
      row->push_back(joints(1, kWaist));
      row->push_back(joints(2, kWaist));
    }
    const Eigen::Vector3d zxy = EulerZXY((*local)[i]);
    row->push_back(zxy[0]);
    row->push_back(zxy[1]);
    row->push_back(zxy[2]);
  }
}

}  // namespace

Eigen::Vector3d BvhRestDirection(int child_joint) {
  switch (child_joint) {
    case kSpine:
    case kChest:
    case kNeck:
    case kHead:
    case kHeadTop: return Eigen::Vector3d::UnitY();
    case kRShoulder: return -Eigen::Vector3d::UnitX();  // the subject's right is -x in the model frame
    case kLShoulder: return Eigen::Vector3d::UnitX();
    case kRHip: return Eigen::Vector3d(-1.0, -0.5, 0.0).normalized();
    case kLHip: return Eigen::Vector3d(1.0, -0.5, 0.0).normalized();
    case kRElbow:
    case kRWrist:
    case kLElbow:
    case kLWrist:
    case kRKnee:
    case kRAnkle:
    case kLKnee:
    case kLAnkle: return -Eigen::Vector3d::UnitY();
    default: PLCR_CHECK_MSG(false, "no bone ends at joint " + std::to_string(child_joint));
  }
}

bool BvhWriteOptions::Check(std::string* error) const {
  if (!(std::isfinite(frame_time) && frame_time > 0 && frame_time <= 3600)) {
    if (error) *error = fmt::format("frame_time must be in (0, 3600] seconds, got {}", frame_time);
    return false;
  }
  return true;
}

namespace {

// Writes the text to the file in pieces of about this size.
constexpr size_t kBvhWriteChunk = size_t{1} << 20;

}  // namespace

// The BVH text of one skeleton, piece by piece: the header once the number
// of frames is known, then one motion line per frame; a failed or missing
// frame repeats the last good line (the rest pose before any).
class BvhFormatter {
 public:
  BvhFormatter(const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& options) : options_(options) {
    std::string why;
    if (!options.Check(&why)) throw OptionError("BVH options", why);
    for (int b = 0; b < kNumBones; ++b) {
      if (!(std::isfinite(bone_lengths[b]) && bone_lengths[b] > 0))
        throw std::invalid_argument(
            fmt::format("FormatBvh: bone {} ({}) has length {}, expected > 0", b, JointName(b + 1), bone_lengths[b]));
    }
    nodes_ = BuildRig(bone_lengths);
    num_channels_ = 6 + 3 * (nodes_.size() - 1);
    rest_line_ = LineOf(std::vector<double>(num_channels_, 0.0));  // waist at the origin, no rotation
  }

  void AppendHeader(int64_t num_frames, std::string* out) const {
    WriteHierarchy(nodes_, out);
    fmt::format_to(std::back_inserter(*out), "MOTION\nFrames: {}\nFrame Time: {:.10g}\n", num_frames,
                   options_.frame_time);
  }

  // joints == nullptr: a missing frame.
  void AppendFrame(const JointPositions* joints, std::string* out) {
    if (joints && joints->allFinite()) {
      PoseChannels(nodes_, *joints, &local_, &row_);
      last_good_line_ = LineOf(row_);
      out->append(last_good_line_);
    } else {
      ++counts_.filled_frames;
      if (last_good_line_.empty()) {
        ++counts_.rest_frames;
        out->append(rest_line_);
      } else {
        out->append(last_good_line_);
      }
    }
    ++counts_.frames;
  }

  const BvhWriteSummary& counts() const { return counts_; }

 private:
  std::string LineOf(const std::vector<double>& values) const {
    PLCR_CHECK(values.size() == num_channels_);
    std::string line;
    for (size_t k = 0; k < values.size(); ++k) {
      if (k > 0) line.push_back(' ');
      fmt::format_to(std::back_inserter(line), "{:.6f}", Clean(values[k]));
    }
    line.push_back('\n');
    return line;
  }

  BvhWriteOptions options_;
  std::vector<RigNode> nodes_;
  size_t num_channels_ = 0;
  std::string rest_line_, last_good_line_;
  std::vector<Eigen::Matrix3d> local_;
  std::vector<double> row_;
  BvhWriteSummary counts_;
};

std::string FormatBvh(const std::vector<JointPositions>& joints_per_frame,
                      const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& options,
                      BvhWriteSummary* summary) {
  BvhFormatter formatter(bone_lengths, options);
  std::string text;
  formatter.AppendHeader(static_cast<int64_t>(joints_per_frame.size()), &text);
  for (const JointPositions& joints : joints_per_frame) formatter.AppendFrame(&joints, &text);
  if (summary) *summary = formatter.counts();
  return text;
}

void WriteBvh(const std::string& path, const std::vector<JointPositions>& joints_per_frame,
              const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& options,
              BvhWriteSummary* summary) {
  BvhFormatter formatter(bone_lengths, options);
  AtomicFileWriter file(path);
  std::string text;
  formatter.AppendHeader(static_cast<int64_t>(joints_per_frame.size()), &text);
  for (const JointPositions& joints : joints_per_frame) {
    formatter.AppendFrame(&joints, &text);
    if (text.size() >= kBvhWriteChunk) {
      file.Write(text);
      text.clear();
    }
  }
  file.Write(text);
  file.Commit();
  if (summary) *summary = formatter.counts();
}

BvhStreamWriter::BvhStreamWriter(const std::string& path, const std::array<double, kNumBones>& bone_lengths,
                                 const BvhWriteOptions& options)
    : path_(path), motion_path_(PartPath(path)), formatter_(std::make_unique<BvhFormatter>(bone_lengths, options)) {
  // Made now (empty), so that a folder where it cannot be written fails at the start.
  AppendToMotionFile("wb");
}

BvhStreamWriter::~BvhStreamWriter() {
  if (!closed_) RemoveTemporaryFile(motion_path_);
}

void BvhStreamWriter::AppendToMotionFile(const char* mode) { AppendToSpool(path_, motion_path_, mode, &motion_); }

void BvhStreamWriter::Add(int64_t index, const JointPositions& joints) {
  PLCR_CHECK_MSG(!closed_, "BvhStreamWriter::Add after Close");
  if (index < 0 || (has_pending_ && index < pending_index_))
    throw std::invalid_argument(fmt::format("BvhStreamWriter::Add: frame index {} after {}", index,
                                            has_pending_ ? pending_index_ : int64_t{-1}));
  if (has_pending_ && index == pending_index_) {
    pending_ = joints;
    return;
  }
  if (has_pending_) formatter_->AppendFrame(&pending_, &motion_);
  // The frames skipped before this one: missing.
  for (int64_t i = pending_index_ + 1; i <= index; ++i) {
    if (i < index) formatter_->AppendFrame(nullptr, &motion_);
    if (motion_.size() >= kBufferBytes) AppendToMotionFile("ab");
  }
  pending_ = joints;
  pending_index_ = index;
  has_pending_ = true;
}

int64_t BvhStreamWriter::frames() const { return has_pending_ ? pending_index_ + 1 : 0; }

BvhWriteSummary BvhStreamWriter::Close() {
  PLCR_CHECK_MSG(!closed_, "BvhStreamWriter::Close twice");
  if (has_pending_) formatter_->AppendFrame(&pending_, &motion_);
  AppendToMotionFile("ab");
  AtomicFileWriter file(path_);
  std::string header;
  formatter_->AppendHeader(formatter_->counts().frames, &header);
  file.Write(header);
  CopySpool(path_, motion_path_, &file);  // the motion lines after the header
  file.Commit();
  closed_ = true;
  RemoveTemporaryFile(motion_path_);
  return formatter_->counts();
}

}  // namespace plcr
