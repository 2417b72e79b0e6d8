// The glTF binary writer (io/gltf_writer.h): the .glb read back by the
// format's rules (header, chunks, alignment, accessors), the forward
// kinematics of its nodes and animation against the input joints and the
// BVH writer's rig, missing frames, nothing left without Close.
#include "io/bvh.h"
#include "io/bvh_writer.h"
#include "io/gltf_writer.h"
#include "skeleton/synthetic.h"
#include "util/error.h"
#include "../common/test_util.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

uint32_t U32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

// A .glb taken apart, with the checks of its container (glTF 2.0, "GLB File Format Specification").
struct Glb {
  json gltf;
  std::string bin;

  explicit Glb(const std::string& path) {
    const std::string file = test::ReadFile(path);
    EXPECT_GE(file.size(), 28u);
    if (file.size() < 28) return;
    EXPECT_EQ(U32(file, 0), 0x46546C67u) << "magic glTF";
    EXPECT_EQ(U32(file, 4), 2u) << "version";
    EXPECT_EQ(U32(file, 8), file.size()) << "length";
    const uint32_t json_length = U32(file, 12);
    EXPECT_EQ(U32(file, 16), 0x4E4F534Au) << "JSON chunk";
    EXPECT_EQ(json_length % 4, 0u);
    gltf = json::parse(file.substr(20, json_length));
    const size_t bin_at = 20 + json_length;
    EXPECT_EQ(U32(file, bin_at + 4), 0x004E4942u) << "BIN chunk";
    const uint32_t bin_length = U32(file, bin_at);
    EXPECT_EQ(bin_length % 4, 0u);
    EXPECT_EQ(bin_at + 8 + bin_length, file.size());
    bin = file.substr(bin_at + 8, bin_length);
    EXPECT_EQ(gltf["buffers"].size(), 1u);
    EXPECT_EQ(gltf["buffers"][0]["byteLength"].get<size_t>(), bin.size());
    EXPECT_EQ(gltf["asset"]["version"], "2.0");
  }

  // The accessor's values (checked: offsets aligned, within its view and the buffer, tightly packed).
  template <typename T>
  std::vector<T> Values(int accessor, int component_type, int components) const {
    const json& a = gltf["accessors"][accessor];
    EXPECT_EQ(a["componentType"].get<int>(), component_type);
    const json& view = gltf["bufferViews"][a["bufferView"].get<int>()];
    EXPECT_FALSE(view.contains("byteStride"));
    const size_t offset = view["byteOffset"].get<size_t>() + a.value("byteOffset", size_t{0});
    const size_t count = a["count"].get<size_t>();
    EXPECT_EQ(offset % 4, 0u);
    EXPECT_LE(a.value("byteOffset", size_t{0}) + count * components * sizeof(T), view["byteLength"].get<size_t>());
    EXPECT_LE(view["byteOffset"].get<size_t>() + view["byteLength"].get<size_t>(), bin.size());
    std::vector<T> values(count * components);
    if (offset + values.size() * sizeof(T) <= bin.size())
      std::memcpy(values.data(), bin.data() + offset, values.size() * sizeof(T));
    return values;
  }
};

std::array<double, kNumBones> LengthsOf(const JointPositions& pose) {
  std::array<double, kNumBones> lengths{};
  for (int j = 1; j < kNumJoints; ++j) lengths[j - 1] = (pose.col(j) - pose.col(JointParent(j))).norm();
  return lengths;
}

// A synthetic walk moved around, every frame's bones made the first frame's lengths (rigid: the
// rig's forward kinematics then gives back the joints, not only the bones' directions).
std::vector<JointPositions> Walk(int frames, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, frames, rng);
  const std::array<double, kNumBones> lengths = LengthsOf(poses[0]);
  for (size_t f = 0; f < poses.size(); ++f) {
    const double t = static_cast<double>(f);
    JointPositions rigid = poses[f];
    rigid.col(kWaist) += Eigen::Vector3d(2.0 * t, 3.0 * std::sin(0.2 * t), -t);
    for (const int j : JointsRootFirst()) {
      const int parent = JointParent(j);
      if (parent >= 0)
        rigid.col(j) = rigid.col(parent) + lengths[j - 1] * (poses[f].col(j) - poses[f].col(parent)).normalized();
    }
    poses[f] = rigid;
  }
  return poses;
}

// Every node's world position (m) at key frame f: the nodes' rest translations, the animation's values.
std::vector<Eigen::Vector3d> NodePositions(const Glb& glb, int f) {
  const json& nodes = glb.gltf["nodes"];
  const size_t n = glb.gltf["skins"][0]["joints"].size();
  std::vector<Eigen::Vector3d> translation(n, Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> rotation(n, Eigen::Quaterniond::Identity());
  for (size_t i = 0; i < n; ++i)
    if (nodes[i].contains("translation"))
      for (int c = 0; c < 3; ++c) translation[i][c] = nodes[i]["translation"][c].get<double>();
  const json& animation = glb.gltf["animations"][0];
  for (const json& channel : animation["channels"]) {
    const json& sampler = animation["samplers"][channel["sampler"].get<int>()];
    const int node = channel["target"]["node"].get<int>();
    const std::string path = channel["target"]["path"];
    if (path == "translation") {
      const std::vector<float> v = glb.Values<float>(sampler["output"].get<int>(), 5126, 3);
      translation[node] = Eigen::Vector3d(v[3 * f], v[3 * f + 1], v[3 * f + 2]);
    } else {
      const std::vector<float> v = glb.Values<float>(sampler["output"].get<int>(), 5126, 4);
      rotation[node] = Eigen::Quaterniond(v[4 * f + 3], v[4 * f], v[4 * f + 1], v[4 * f + 2]);  // w x y z
    }
  }
  std::vector<Eigen::Vector3d> position(n);
  std::vector<Eigen::Quaterniond> global(n);
  for (size_t i = 0; i < n; ++i) {
    int parent = -1;
    for (size_t p = 0; p < n; ++p)
      for (const json& c : nodes[p].value("children", json::array()))
        if (c.get<size_t>() == i) parent = static_cast<int>(p);
    if (parent < 0) {
      position[i] = translation[i];
      global[i] = rotation[i];
    } else {
      position[i] = position[parent] + global[parent] * translation[i];
      global[i] = global[parent] * rotation[i];
    }
  }
  return position;
}

// The input joint at each node that is a plcr joint (the link joints sit at waist and chest).
int JointOfNode(const std::string& name) {
  for (int j = 0; j < kNumJoints; ++j)
    if (name == JointName(j)) return j;
  return -1;
}

TEST(GltfWriter, ForwardKinematicsOfTheFileGivesTheJointsBack) {
  const std::vector<JointPositions> poses = Walk(150, 3);  // three blocks of the spool, the last partial
  const std::array<double, kNumBones> lengths = LengthsOf(poses[0]);
  for (const JointPositions& p : poses)
    for (int b = 0; b < kNumBones; ++b)
      ASSERT_NEAR((p.col(b + 1) - p.col(JointParent(b + 1))).norm(), lengths[b], 1e-6);
  test::TempDir dir;
  const std::string path = dir / "track_2.glb";
  GltfStreamWriter writer(path, lengths, GltfWriteOptions{0.04, "track_2"});
  for (size_t f = 0; f < poses.size(); ++f) writer.Add(static_cast<int64_t>(f), poses[f]);
  EXPECT_EQ(writer.frames(), 150);
  const GltfWriteSummary summary = writer.Close();
  EXPECT_EQ(summary.frames, 150);
  EXPECT_EQ(summary.filled_frames, 0);
  EXPECT_EQ(fs::directory_iterator(dir.path())->path().filename(), "track_2.glb");  // no temporary left
  const Glb glb(path);
  const json& g = glb.gltf;
  ASSERT_EQ(g["nodes"].size(), 22u);  // 18 joints, 4 link joints; no mesh unless asked for
  ASSERT_EQ(g["skins"][0]["joints"].size(), 22u);
  EXPECT_EQ(g["scenes"][0]["nodes"], json::array({0}));
  EXPECT_FALSE(g.contains("meshes"));
  EXPECT_EQ(g["nodes"][0]["name"], "waist");
  const json& animation = g["animations"][0];
  EXPECT_EQ(animation["channels"].size(), 18u);  // the waist's translation, the 17 nodes that aim a bone
  const int times = animation["samplers"][0]["input"].get<int>();
  EXPECT_EQ(g["accessors"][times]["type"], "SCALAR");
  EXPECT_EQ(g["accessors"][times]["count"], 150);
  EXPECT_NEAR(g["accessors"][times]["max"][0].get<double>(), 149 * 0.04, 1e-6);
  const std::vector<float> t = glb.Values<float>(times, 5126, 1);
  EXPECT_FLOAT_EQ(t[100], 4.0f);
  for (const json& sampler : animation["samplers"]) {
    EXPECT_EQ(sampler["interpolation"], "LINEAR");
    EXPECT_EQ(sampler["input"].get<int>(), times);
    EXPECT_EQ(g["accessors"][sampler["output"].get<int>()]["count"], 150);
  }
  for (const json& channel : animation["channels"]) {
    const std::string type =
        g["accessors"][animation["samplers"][channel["sampler"].get<int>()]["output"].get<int>()]["type"];
    EXPECT_EQ(type, channel["target"]["path"] == "translation" ? "VEC3" : "VEC4");
  }
  double worst = 0;
  for (int f = 0; f < 150; ++f) {
    const std::vector<Eigen::Vector3d> at = NodePositions(glb, f);
    for (size_t i = 0; i < at.size(); ++i) {
      const int joint = JointOfNode(g["nodes"][i]["name"]);
      if (joint < 0) continue;
      worst = std::max(worst, (at[i] - poses[f].col(joint) * 0.01).norm());
    }
  }
  EXPECT_LT(worst, 1e-4) << "metres";
  std::cout << "[ info ] worst joint error " << worst << " m\n";
}

TEST(GltfWriter, TheBvhWritersRigAndRotations) {
  const std::vector<JointPositions> poses = Walk(20, 8);
  std::array<double, kNumBones> lengths = LengthsOf(poses[0]);
  lengths[4] *= 1.3;  // not the poses' own lengths: the bones' directions are kept, as in the BVH
  test::TempDir dir;
  GltfStreamWriter writer(dir / "a.glb", lengths, GltfWriteOptions{});
  for (size_t f = 0; f < poses.size(); ++f) writer.Add(static_cast<int64_t>(f), poses[f]);
  writer.Close();
  const Glb glb(dir / "a.glb");
  const BvhMotion bvh = ParseBvh(FormatBvh(poses, lengths, BvhWriteOptions{}), "a.bvh");
  std::vector<int> bvh_joints;  // the BVH's joints without the End Sites: the glb's nodes in order
  for (size_t j = 0; j < bvh.joints.size(); ++j)
    if (!bvh.joints[j].is_end_site) bvh_joints.push_back(static_cast<int>(j));
  ASSERT_EQ(bvh_joints.size(), 22u);
  for (size_t i = 0; i < bvh_joints.size(); ++i)
    EXPECT_EQ(glb.gltf["nodes"][i]["name"], bvh.joints[bvh_joints[i]].name);
  double worst = 0;
  for (int f = 0; f < 20; ++f) {
    const std::vector<Eigen::Vector3d> glb_m = NodePositions(glb, f);
    const std::vector<Eigen::Vector3d> bvh_cm = bvh.ForwardKinematics(f);
    for (size_t i = 0; i < bvh_joints.size(); ++i)
      worst = std::max(worst, (glb_m[i] * 100 - bvh_cm[bvh_joints[i]]).norm());
  }
  EXPECT_LT(worst, 1e-2) << "cm";
}

TEST(GltfWriter, MissingFramesKeepThePreviousPoseAndRestBeforeAny) {
  const std::vector<JointPositions> poses = Walk(12, 5);
  test::TempDir dir;
  GltfStreamWriter writer(dir / "m.glb", LengthsOf(poses[0]), GltfWriteOptions{0.1, "m"});
  JointPositions broken = poses[6];
  broken(1, kLKnee) = std::numeric_limits<double>::quiet_NaN();
  writer.Add(2, poses[2]);  // 0, 1: before any pose
  writer.Add(3, poses[3]);
  writer.Add(6, broken);  // 4, 5 missing, 6 not finite
  for (int f = 7; f < 12; ++f) writer.Add(f, poses[f]);
  EXPECT_THROW(writer.Add(11, poses[11]), std::invalid_argument);  // the same frame again
  EXPECT_THROW(writer.Add(4, poses[4]), std::invalid_argument);
  const GltfWriteSummary summary = writer.Close();
  EXPECT_EQ(summary.frames, 12);
  EXPECT_EQ(summary.filled_frames, 5);
  EXPECT_EQ(summary.rest_frames, 2);
  const Glb glb(dir / "m.glb");
  const std::vector<float> ibm = glb.Values<float>(glb.gltf["skins"][0]["inverseBindMatrices"].get<int>(), 5126, 16);
  for (int f = 0; f < 12; ++f) {
    const int source = f < 2 ? -1 : (f >= 4 && f <= 6) ? 3 : f;
    const std::vector<Eigen::Vector3d> at = NodePositions(glb, f);
    for (size_t i = 0; i < at.size(); ++i) {
      const int joint = JointOfNode(glb.gltf["nodes"][i]["name"]);
      if (joint < 0) continue;
      if (source < 0) {  // the rest pose: the waist at the origin, every node where its inverse bind matrix says
        const Eigen::Vector3d rest(-ibm[16 * i + 12], -ibm[16 * i + 13], -ibm[16 * i + 14]);
        EXPECT_LT((at[i] - rest).norm(), 1e-6) << "frame " << f << " node " << i;
      } else {
        EXPECT_LT((at[i] - poses[source].col(joint) * 0.01).norm(), 1e-4) << "frame " << f << " joint " << joint;
      }
    }
  }
}

TEST(GltfWriter, MeshSkinAndAccessorsAreByTheSpec) {
  const std::vector<JointPositions> poses = Walk(3, 9);
  test::TempDir dir;
  GltfWriteOptions options;
  options.mesh = true;
  GltfStreamWriter writer(dir / "s.glb", LengthsOf(poses[0]), options);
  for (int f = 0; f < 3; ++f) writer.Add(f, poses[f]);
  writer.Close();
  const Glb glb(dir / "s.glb");
  const json& g = glb.gltf;
  ASSERT_EQ(g["nodes"].size(), 23u);  // the rig's 22 and the mesh's
  EXPECT_EQ(g["scenes"][0]["nodes"], json::array({0, 22}));
  EXPECT_EQ(g["nodes"][22]["skin"], 0);
  EXPECT_EQ(g["nodes"][22]["mesh"], 0);
  const json& primitive = g["meshes"][0]["primitives"][0];
  const json& position = g["accessors"][primitive["attributes"]["POSITION"].get<int>()];
  const std::vector<float> p = glb.Values<float>(primitive["attributes"]["POSITION"].get<int>(), 5126, 3);
  ASSERT_EQ(p.size() % 3, 0u);
  EXPECT_EQ(position["count"].get<size_t>(), 22u * 24);  // a box per bone and per End Site
  for (int c = 0; c < 3; ++c) {
    float lo = p[c], hi = p[c];
    for (size_t v = c; v < p.size(); v += 3) lo = std::min(lo, p[v]), hi = std::max(hi, p[v]);
    EXPECT_EQ(position["min"][c].get<double>(), lo);
    EXPECT_EQ(position["max"][c].get<double>(), hi);
  }
  const size_t vertices = position["count"].get<size_t>();
  const std::vector<uint8_t> joints = glb.Values<uint8_t>(primitive["attributes"]["JOINTS_0"].get<int>(), 5121, 4);
  const std::vector<float> weights = glb.Values<float>(primitive["attributes"]["WEIGHTS_0"].get<int>(), 5126, 4);
  const std::vector<float> normals = glb.Values<float>(primitive["attributes"]["NORMAL"].get<int>(), 5126, 3);
  ASSERT_EQ(joints.size(), 4 * vertices);
  for (size_t v = 0; v < vertices; ++v) {
    EXPECT_LT(joints[4 * v], 22);
    EXPECT_FLOAT_EQ(weights[4 * v] + weights[4 * v + 1] + weights[4 * v + 2] + weights[4 * v + 3], 1.0f);
    EXPECT_NEAR(Eigen::Vector3f(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]).norm(), 1.0f, 1e-6);
  }
  const std::vector<uint16_t> indices = glb.Values<uint16_t>(primitive["indices"].get<int>(), 5123, 1);
  EXPECT_EQ(indices.size(), 22u * 36);
  for (const uint16_t i : indices) EXPECT_LT(i, vertices);
  // The inverse bind matrices undo the rest positions: each maps its node's rest position to the origin.
  const json& skin = g["skins"][0];
  const std::vector<float> ibm = glb.Values<float>(skin["inverseBindMatrices"].get<int>(), 5126, 16);
  EXPECT_EQ(g["accessors"][skin["inverseBindMatrices"].get<int>()]["type"], "MAT4");
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  for (int i : {0, 1, 2}) {  // waist, spine, chest: straight up
    if (g["nodes"][i].contains("translation")) rest.y() += g["nodes"][i]["translation"][1].get<double>();
    EXPECT_NEAR(ibm[16 * i + 13], -rest.y(), 1e-6);
    EXPECT_EQ(ibm[16 * i + 15], 1.0f);
  }
  // Quaternions of a channel keep their sign from frame to frame.
  const json& animation = g["animations"][0];
  for (const json& sampler : animation["samplers"]) {
    if (g["accessors"][sampler["output"].get<int>()]["type"] != "VEC4") continue;
    const std::vector<float> q = glb.Values<float>(sampler["output"].get<int>(), 5126, 4);
    for (size_t f = 1; f < 3; ++f) {
      float dot = 0;
      for (int c = 0; c < 4; ++c) dot += q[4 * f + c] * q[4 * (f - 1) + c];
      EXPECT_GE(dot, 0.0f);
    }
  }
}

TEST(GltfWriter, NothingLeftWithoutCloseAndErrorsNameThePath) {
  const std::vector<JointPositions> poses = Walk(100, 1);
  test::TempDir dir;
  {
    GltfStreamWriter writer(dir / "gone.glb", LengthsOf(poses[0]), GltfWriteOptions{});
    for (int f = 0; f < 100; ++f) writer.Add(f, poses[f]);  // a block in the temporary
    EXPECT_FALSE(fs::is_empty(dir.path()));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  std::array<double, kNumBones> bad = LengthsOf(poses[0]);
  bad[3] = 0;
  EXPECT_THROW(GltfStreamWriter(dir / "b.glb", bad, GltfWriteOptions{}), std::invalid_argument);
  EXPECT_THROW(GltfStreamWriter(dir / "b.glb", LengthsOf(poses[0]), GltfWriteOptions{0, "x"}), OptionError);
  EXPECT_THROW(GltfStreamWriter(dir / "b.glb", LengthsOf(poses[0]), GltfWriteOptions{0.1, ""}), OptionError);
  const std::string missing = dir / "no/such/folder/c.glb";
  try {
    GltfStreamWriter writer(missing, LengthsOf(poses[0]), GltfWriteOptions{});
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  // No frame: a file with the rig and no animation.
  GltfStreamWriter empty(dir / "e.glb", LengthsOf(poses[0]), GltfWriteOptions{});
  EXPECT_EQ(empty.Close().frames, 0);
  const Glb glb(dir / "e.glb");
  EXPECT_FALSE(glb.gltf.contains("animations"));
  EXPECT_EQ(glb.gltf["nodes"].size(), 22u);
}

}  // namespace
}  // namespace plcr
