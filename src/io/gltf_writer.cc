// glTF binary writer: the BVH's rig (internal/rig.h) as a skinned, animated
// armature; the animation spooled in blocks and taken apart channel by
// channel at Close. See gltf_writer.h for the file's layout.
#include "io/gltf_writer.h"

#include "internal/rig.h"
#include "internal/spool.h"

#include "util/error.h"
#include "util/file.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

namespace plcr {

static_assert(std::endian::native == std::endian::little, "the GLB's numbers are the host's, little-endian");

namespace {

using nlohmann::json;

constexpr double kMetresPerCentimetre = 0.01;
constexpr int64_t kBlockFrames = 64;        // frames per block of the spool
constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kGlbVersion = 2;
constexpr uint32_t kJsonChunk = 0x4E4F534A;  // "JSON"
constexpr uint32_t kBinChunk = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr double kBoxHalfWidthMetres = 0.012;  // a bone's box, at most a quarter of its length

template <typename T>
void AppendValues(const std::vector<T>& values, std::string* out) {
  const size_t at = out->size();
  out->resize(at + values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(out->data() + at, values.data(), values.size() * sizeof(T));
}

void AppendU32(uint32_t v, std::string* out) { AppendValues(std::vector<uint32_t>{v}, out); }

// The JSON's bufferViews and accessors, and the BIN chunk's bytes before the
// animation (which follows them, written at Close from the spool).
struct GlbLayout {
  json views = json::array(), accessors = json::array();
  std::string bin;      // the BIN chunk's first part (the rig and the mesh)
  uint64_t length = 0;  // the BIN chunk's bytes so far, this part and the animation's

  // A bufferView of size bytes at the end (size a multiple of 4 but for the last of bin).
  int View(uint64_t size, int target) {
    json view = {{"buffer", 0}, {"byteOffset", length}, {"byteLength", size}};
    if (target) view["target"] = target;
    views.push_back(view);
    length += size;
    return static_cast<int>(views.size()) - 1;
  }
  int Accessor(int view, int64_t count, int component, const char* type, const json& min = nullptr,
               const json& max = nullptr) {
    json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    if (!min.is_null()) a["min"] = min;
    if (!max.is_null()) a["max"] = max;
    accessors.push_back(a);
    return static_cast<int>(accessors.size()) - 1;
  }
  // Data of the first part, padded to 4 bytes after it.
  template <typename T>
  int Static(const std::vector<T>& values, int64_t count, int component, const char* type, int target,
             const json& min = nullptr, const json& max = nullptr) {
    PLCR_CHECK(length == bin.size());
    AppendValues(values, &bin);
    const int view = View(values.size() * sizeof(T), target);
    while (bin.size() % 4) bin.push_back('\0');
    length = bin.size();
    return Accessor(view, count, component, type, min, max);
  }
};

// The mesh: a box per bone, each vertex wholly on one joint.
struct BoneBoxes {
  std::vector<float> positions, normals, weights;
  std::vector<uint8_t> joints;
  std::vector<uint16_t> indices;

  // A box from a to b (metres) moved by joint (a node index).
  void Add(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int joint) {
    const double length = (b - a).norm();
    if (!(length > 0)) return;
    const Eigen::Vector3d z = (b - a) / length;
    const Eigen::Vector3d helper = std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x = helper.cross(z).normalized();
    const Eigen::Vector3d y = z.cross(x);  // x, y, z right-handed
    const double h = std::min(kBoxHalfWidthMetres, 0.25 * length);
    const Eigen::Vector3d centre = 0.5 * (a + b);
    // Per face: normal n, tangents t1, t2 (t1 x t2 = n), half extents e1, e2.
    const struct {
      Eigen::Vector3d n, t1, t2;
      double e1, e2, depth;
    } faces[] = {{x, y, z, h, length / 2, h},  {-x, z, y, length / 2, h, h}, {y, z, x, length / 2, h, h},
                 {-y, x, z, h, length / 2, h}, {z, x, y, h, h, length / 2},  {-z, y, x, h, h, length / 2}};
    for (const auto& f : faces) {
      const uint16_t first = static_cast<uint16_t>(positions.size() / 3);
      const Eigen::Vector3d c = centre + f.depth * f.n;
      const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};  // counter-clockwise seen from n
      for (const auto& k : corners) {
        const Eigen::Vector3d p = c + k[0] * f.e1 * f.t1 + k[1] * f.e2 * f.t2;
        for (int i = 0; i < 3; ++i) {
          positions.push_back(static_cast<float>(p[i]));
          normals.push_back(static_cast<float>(f.n[i]));
        }
        joints.insert(joints.end(), {static_cast<uint8_t>(joint), 0, 0, 0});
        weights.insert(weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
      }
      for (const int i : {0, 1, 2, 0, 2, 3}) indices.push_back(static_cast<uint16_t>(first + i));
    }
  }
};

// The rest positions of the nodes (model frame, metres).
std::vector<Eigen::Vector3d> RestPositionsMetres(const std::vector<RigNode>& nodes) {
  std::vector<Eigen::Vector3d> rest(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i)
    rest[i] = (nodes[i].parent < 0 ? Eigen::Vector3d::Zero() : rest[nodes[i].parent]) +
              nodes[i].offset * kMetresPerCentimetre;
  return rest;
}

json FloatTriple(const Eigen::Vector3d& v) {
  return json::array({static_cast<double>(static_cast<float>(v.x())), static_cast<double>(static_cast<float>(v.y())),
                      static_cast<double>(static_cast<float>(v.z()))});
}

}  // namespace

bool GltfWriteOptions::Check(std::string* error) const {
  if (!(std::isfinite(frame_time) && frame_time > 0 && frame_time <= 3600)) {
    if (error) *error = fmt::format("frame_time must be in (0, 3600] seconds, got {}", frame_time);
    return false;
  }
  if (name.empty()) {
    if (error) *error = "name must not be empty";
    return false;
  }
  return true;
}

// The rig, the frames' values in blocks (spooled), and the file made of both.
class GltfAnimationSpool {
 public:
  GltfAnimationSpool(const std::string& path, const std::array<double, kNumBones>& bone_lengths)
      : path_(path), spool_path_(PartPath(path)) {
    for (int b = 0; b < kNumBones; ++b) {
      if (!(std::isfinite(bone_lengths[b]) && bone_lengths[b] > 0))
        throw std::invalid_argument(fmt::format("GltfStreamWriter: bone {} ({}) has length {}, expected > 0", b,
                                                JointName(b + 1), bone_lengths[b]));
    }
    nodes_ = BuildRig(bone_lengths);
    for (size_t i = 0; i < nodes_.size(); ++i)
      if (nodes_[i].aim_to >= 0) animated_.push_back(static_cast<int>(i));
    values_per_frame_ = 3 + 4 * animated_.size();
    rest_.assign(values_per_frame_, 0.0f);
    for (size_t k = 0; k < animated_.size(); ++k) rest_[3 + 4 * k + 3] = 1.0f;  // identity: w = 1
    block_.assign(kBlockFrames * values_per_frame_, 0.0f);
    Spill("wb");  // made now (empty): a folder where it cannot be written fails at the start
  }
  ~GltfAnimationSpool() {
    if (!closed_) RemoveTemporaryFile(spool_path_);
  }

  void AppendFrame(const JointPositions* joints_cm);
  int64_t frames() const { return counts_.frames; }
  GltfWriteSummary Close(const GltfWriteOptions& options);

 private:
  void Spill(const char* mode) { AppendToSpool(path_, spool_path_, mode, &spill_); }
  void FlushBlock();
  json Json(const GltfWriteOptions& options, GlbLayout* layout) const;
  void AddRig(const GltfWriteOptions& options, json* gltf, GlbLayout* layout) const;
  void AddAnimation(const GltfWriteOptions& options, json* gltf, GlbLayout* layout) const;
  void WriteAnimation(const GltfWriteOptions& options, AtomicFileWriter* file) const;

  std::string path_, spool_path_;
  std::vector<RigNode> nodes_;
  std::vector<int> animated_;    // the nodes with a rotation channel (those that aim a bone)
  size_t values_per_frame_ = 0;  // the waist's translation, then a quaternion per animated node
  std::vector<float> rest_, last_good_, current_;
  std::vector<Eigen::Matrix3d> local_;
  // The block's frames channel by channel: the translations (kBlockFrames * 3), then each quaternion channel's.
  std::vector<float> block_;
  int64_t block_frames_ = 0;
  std::string spill_;
  GltfWriteSummary counts_;
  bool closed_ = false;
};

void GltfAnimationSpool::AppendFrame(const JointPositions* joints_cm) {
  if (joints_cm) {
    RigLocalRotations(nodes_, *joints_cm, &local_);
    current_.resize(values_per_frame_);
    for (int i = 0; i < 3; ++i) current_[i] = static_cast<float>((*joints_cm)(i, kWaist) * kMetresPerCentimetre);
    for (size_t k = 0; k < animated_.size(); ++k) {
      Eigen::Vector4d q = Eigen::Quaterniond(local_[animated_[k]]).normalized().coeffs();  // x y z w
      // One sign along the channel: the interpolation between frames takes the short way.
      const float* previous = last_good_.empty() ? &rest_[3 + 4 * k] : &last_good_[3 + 4 * k];
      double dot = 0;
      for (int c = 0; c < 4; ++c) dot += q[c] * previous[c];
      if (dot < 0) q = -q;
      for (int c = 0; c < 4; ++c) current_[3 + 4 * k + c] = static_cast<float>(q[c]);
    }
    last_good_ = current_;
  } else {
    ++counts_.filled_frames;
    if (last_good_.empty()) ++counts_.rest_frames;
  }
  const std::vector<float>& values = joints_cm ? current_ : last_good_.empty() ? rest_ : last_good_;
  for (int i = 0; i < 3; ++i) block_[block_frames_ * 3 + i] = values[i];
  for (size_t k = 0; k < animated_.size(); ++k)
    for (int c = 0; c < 4; ++c) block_[kBlockFrames * (3 + 4 * k) + block_frames_ * 4 + c] = values[3 + 4 * k + c];
  ++block_frames_;
  ++counts_.frames;
  if (block_frames_ == kBlockFrames) FlushBlock();
}

// The block's channels, each its frames' values only, to the spool.
void GltfAnimationSpool::FlushBlock() {
  if (block_frames_ == 0) return;
  const size_t n = static_cast<size_t>(block_frames_);
  spill_.append(reinterpret_cast<const char*>(block_.data()), n * 3 * sizeof(float));
  for (size_t k = 0; k < animated_.size(); ++k)
    spill_.append(reinterpret_cast<const char*>(block_.data() + kBlockFrames * (3 + 4 * k)), n * 4 * sizeof(float));
  block_frames_ = 0;
  Spill("ab");
}

// The nodes, the skin and the mesh (their data to layout->bin).
void GltfAnimationSpool::AddRig(const GltfWriteOptions& options, json* gltf, GlbLayout* layout) const {
  const std::vector<Eigen::Vector3d> rest = RestPositionsMetres(nodes_);
  const int num_nodes = static_cast<int>(nodes_.size());
  json nodes = json::array(), joints = json::array();
  std::vector<float> inverse_bind;
  BoneBoxes boxes;
  for (int i = 0; i < num_nodes; ++i) {
    const RigNode& n = nodes_[i];
    json node = {{"name", n.name}};
    if (n.parent >= 0 && !n.offset.isZero()) node["translation"] = FloatTriple(n.offset * kMetresPerCentimetre);
    json children = json::array();
    for (int c = i + 1; c < num_nodes; ++c)
      if (nodes_[c].parent == i) children.push_back(c);
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
    joints.push_back(i);
    // Column-major 4x4: the inverse of the rest transform (a translation to the node's rest position).
    for (int k = 0; k < 16; ++k) inverse_bind.push_back(k % 5 == 0 ? 1.0f : 0.0f);
    for (int c = 0; c < 3; ++c) inverse_bind[16 * i + 12 + c] = static_cast<float>(-rest[i][c]);
    if (n.parent >= 0) boxes.Add(rest[n.parent], rest[i], n.parent);  // the bone the parent aims
    if (n.leaf) boxes.Add(rest[i], rest[i] + n.end_site * kMetresPerCentimetre, i);
  }
  const int ibm = layout->Static(inverse_bind, num_nodes, kFloat, "MAT4", 0);
  (*gltf)["skins"] =
      json::array({{{"name", options.name}, {"joints", joints}, {"skeleton", 0}, {"inverseBindMatrices", ibm}}});
  if (!options.mesh) {
    (*gltf)["nodes"] = nodes;
    (*gltf)["scenes"] = json::array({{{"name", options.name}, {"nodes", {0}}}});
    return;
  }
  nodes.push_back({{"name", options.name + "_mesh"}, {"mesh", 0}, {"skin", 0}});
  (*gltf)["nodes"] = nodes;
  (*gltf)["scenes"] = json::array({{{"name", options.name}, {"nodes", {0, num_nodes}}}});
  json min = json::array(), max = json::array();
  for (int c = 0; c < 3; ++c) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (size_t v = c; v < boxes.positions.size(); v += 3) {
      lo = std::min(lo, boxes.positions[v]);
      hi = std::max(hi, boxes.positions[v]);
    }
    min.push_back(static_cast<double>(lo));
    max.push_back(static_cast<double>(hi));
  }
  const int64_t vertices = static_cast<int64_t>(boxes.positions.size() / 3);
  json attributes = {{"POSITION", layout->Static(boxes.positions, vertices, kFloat, "VEC3", kArrayBuffer, min, max)},
                     {"NORMAL", layout->Static(boxes.normals, vertices, kFloat, "VEC3", kArrayBuffer)},
                     {"JOINTS_0", layout->Static(boxes.joints, vertices, kUnsignedByte, "VEC4", kArrayBuffer)},
                     {"WEIGHTS_0", layout->Static(boxes.weights, vertices, kFloat, "VEC4", kArrayBuffer)}};
  const int indices = layout->Static(boxes.indices, static_cast<int64_t>(boxes.indices.size()), kUnsignedShort,
                                     "SCALAR", kElementArrayBuffer);
  (*gltf)["meshes"] =
      json::array({{{"name", options.name + "_mesh"},
                    {"primitives", json::array({{{"attributes", attributes}, {"indices", indices}, {"mode", 4}}})}}});
}

// The animation's accessors: the times, then the channels in the spool's order (data written by WriteAnimation).
void GltfAnimationSpool::AddAnimation(const GltfWriteOptions& options, json* gltf, GlbLayout* layout) const {
  const int64_t frames = counts_.frames;
  if (frames == 0) return;
  const double last_time =
      static_cast<double>(static_cast<float>(static_cast<double>(frames - 1) * options.frame_time));
  const int times = layout->Accessor(layout->View(frames * 4, 0), frames, kFloat, "SCALAR", json::array({0.0}),
                                     json::array({last_time}));
  json samplers = json::array(), channels = json::array();
  auto add = [&](int node, const char* path, const char* type, int size) {
    const int output = layout->Accessor(layout->View(frames * size, 0), frames, kFloat, type);
    channels.push_back({{"sampler", samplers.size()}, {"target", {{"node", node}, {"path", path}}}});
    samplers.push_back({{"input", times}, {"output", output}, {"interpolation", "LINEAR"}});
  };
  add(0, "translation", "VEC3", 12);
  for (const int node : animated_) add(node, "rotation", "VEC4", 16);
  (*gltf)["animations"] = json::array({{{"name", options.name}, {"channels", channels}, {"samplers", samplers}}});
}

json GltfAnimationSpool::Json(const GltfWriteOptions& options, GlbLayout* layout) const {
  json gltf = {{"asset", {{"version", "2.0"}, {"generator", "plcr"}}}, {"scene", 0}};
  AddRig(options, &gltf, layout);
  AddAnimation(options, &gltf, layout);
  gltf["accessors"] = layout->accessors;
  gltf["bufferViews"] = layout->views;
  gltf["buffers"] = json::array({{{"byteLength", layout->length}}});
  return gltf;
}

// The times, then the translation channel and each rotation channel, each gathered from the spool's blocks.
void GltfAnimationSpool::WriteAnimation(const GltfWriteOptions& options, AtomicFileWriter* file) const {
  const int64_t frames = counts_.frames;
  std::vector<float> times;
  for (int64_t i = 0; i < frames; ++i) {
    times.push_back(static_cast<float>(static_cast<double>(i) * options.frame_time));
    if (times.size() == 16384 || i == frames - 1) {
      std::string bytes;
      AppendValues(times, &bytes);
      file->Write(bytes);
      times.clear();
    }
  }
  if (frames == 0) return;
  SpoolReader spool(path_, spool_path_);
  const int64_t frame_bytes = static_cast<int64_t>(values_per_frame_ * sizeof(float));
  const int64_t blocks = (frames + kBlockFrames - 1) / kBlockFrames;
  std::string piece;
  for (size_t channel = 0; channel <= animated_.size(); ++channel) {
    for (int64_t b = 0; b < blocks; ++b) {
      const int64_t n = std::min(kBlockFrames, frames - b * kBlockFrames);
      const int64_t size = channel == 0 ? n * 12 : n * 16;
      const int64_t within = channel == 0 ? 0 : n * 12 + static_cast<int64_t>(channel - 1) * n * 16;
      spool.Read(b * kBlockFrames * frame_bytes + within, static_cast<size_t>(size), &piece);
      file->Write(piece);
    }
  }
}

GltfWriteSummary GltfAnimationSpool::Close(const GltfWriteOptions& options) {
  FlushBlock();
  GlbLayout layout;
  const json gltf = Json(options, &layout);
  std::string json_text = gltf.dump();
  while (json_text.size() % 4) json_text.push_back(' ');
  const uint64_t total = 12 + 8 + json_text.size() + 8 + layout.length;
  if (total > std::numeric_limits<uint32_t>::max())
    throw OutputError(
        path_, fmt::format("{} frames make a glTF binary of {} bytes, more than its 4 GiB", counts_.frames, total));
  AtomicFileWriter file(path_);
  std::string head;
  AppendU32(kGlbMagic, &head);
  AppendU32(kGlbVersion, &head);
  AppendU32(static_cast<uint32_t>(total), &head);
  AppendU32(static_cast<uint32_t>(json_text.size()), &head);
  AppendU32(kJsonChunk, &head);
  file.Write(head);
  file.Write(json_text);
  head.clear();
  AppendU32(static_cast<uint32_t>(layout.length), &head);
  AppendU32(kBinChunk, &head);
  file.Write(head);
  file.Write(layout.bin);
  WriteAnimation(options, &file);
  file.Commit();
  closed_ = true;
  RemoveTemporaryFile(spool_path_);
  return counts_;
}

GltfStreamWriter::GltfStreamWriter(const std::string& path, const std::array<double, kNumBones>& bone_lengths,
                                   const GltfWriteOptions& options)
    : path_(path), options_(options) {
  std::string why;
  if (!options_.Check(&why)) throw OptionError("glTF options", why);
  spool_ = std::make_unique<GltfAnimationSpool>(path, bone_lengths);
}

GltfStreamWriter::~GltfStreamWriter() = default;

void GltfStreamWriter::Add(int64_t index, const JointPositions& joints_cm) {
  PLCR_CHECK_MSG(!closed_, "GltfStreamWriter::Add after Close");
  if (index < spool_->frames())  // backwards, or the same frame again
    throw std::invalid_argument(
        fmt::format("GltfStreamWriter::Add: frame index {} after {}", index, spool_->frames() - 1));
  while (spool_->frames() < index) spool_->AppendFrame(nullptr);
  spool_->AppendFrame(joints_cm.allFinite() ? &joints_cm : nullptr);
}

int64_t GltfStreamWriter::frames() const { return spool_->frames(); }

GltfWriteSummary GltfStreamWriter::Close() {
  PLCR_CHECK_MSG(!closed_, "GltfStreamWriter::Close twice");
  const GltfWriteSummary summary = spool_->Close(options_);
  closed_ = true;
  return summary;
}

}  // namespace plcr
