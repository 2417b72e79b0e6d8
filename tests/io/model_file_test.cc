#include "io/model_file.h"
#include "model/train.h"
#include "skeleton/synthetic.h"
#include "util/error.h"
#include "util/file.h"
#include "../common/synthetic_model.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>

namespace plcr {
namespace {

const PoseModel& SmallModel() {
  static const PoseModel model = [] {
    PoseModel m = test::TrainSyntheticModel(
        test::SyntheticTrainingSet({SyntheticFamily::kWalk, SyntheticFamily::kJump}, 120, 5), 3);
    m.data.num_poses = 240;
    m.data.num_trials = 2;
    m.data.stride = 1;
    m.data.poses_per_category = {{"walking", 120}, {"jumping", 120}};
    m.data.trials = {"w_01", "j_01"};
    m.metadata = {{"license", "test only"}, {"sources", "synthetic"}};
    return m;
  }();
  return model;
}

std::string ErrorOf(const std::string& bytes) {
  try {
    DeserializeModel(bytes, "m.plcr");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelFile, MetadataRoundTripsAndVersion1FilesAreStillRead) {
  const PoseModel& model = SmallModel();
  const std::string v2 = SerializeModel(model);
  const PoseModel back = DeserializeModel(v2, "m.plcr");
  EXPECT_EQ(back.metadata, model.metadata);
  // The same model as format version 1: no metadata map at the end.
  PoseModel bare = model;
  bare.metadata.clear();
  std::string v1 = SerializeModel(bare);
  v1.resize(v1.size() - 4);  // the metadata count (0)
  const auto put32 = [&](size_t at, uint32_t v) {
    for (int b = 0; b < 4; ++b) v1[at + b] = static_cast<char>((v >> (8 * b)) & 0xFF);
  };
  put32(8, 1);  // version
  const uint64_t payload = v1.size() - 32;
  for (int b = 0; b < 8; ++b) v1[16 + b] = static_cast<char>((payload >> (8 * b)) & 0xFF);
  put32(24, Crc32(v1.data() + 32, payload));
  const PoseModel old = DeserializeModel(v1, "old.plcr");
  EXPECT_TRUE(old.metadata.empty());
  EXPECT_EQ(SerializeModel(old), SerializeModel(bare));
}

TEST(ModelFile, RoundTripIsIdentical) {
  test::TempDir dir;
  const PoseModel& model = SmallModel();
  WriteModel(model, dir / "m.plcr");
  const PoseModel back = ReadModel(dir / "m.plcr");
  EXPECT_EQ(SerializeModel(back), SerializeModel(model));
  EXPECT_EQ(ModelId(back), ModelId(model));
  ASSERT_EQ(back.NumNodes(), model.NumNodes());
  for (int i = 0; i < model.NumNodes(); ++i) {
    EXPECT_EQ(back.blocks[i].bases, model.blocks[i].bases);
    EXPECT_EQ(back.nodes[i].children, model.nodes[i].children);
    EXPECT_EQ(back.nodes[i].leaf_reason, model.nodes[i].leaf_reason);
  }
  ASSERT_EQ(back.category_blocks.size(), 2u);
  EXPECT_EQ(back.category_blocks[0].category, "jumping");
  EXPECT_EQ(back.category_blocks[1].num_poses, 120);
  EXPECT_EQ(back.category_blocks[1].block.bases, model.category_blocks[1].block.bases);
  EXPECT_EQ(back.global_mean, model.global_mean);
  EXPECT_EQ(back.training_options, model.training_options);
  EXPECT_EQ(back.data.trials, model.data.trials);
  EXPECT_EQ(back.data.poses_per_category, model.data.poses_per_category);
  EXPECT_EQ(back.skeleton.mean_bone_length(), model.skeleton.mean_bone_length());
}

TEST(ModelFile, CorruptionIsRefusedWithAClearMessage) {
  const std::string good = SerializeModel(SmallModel());
  ASSERT_EQ(ErrorOf(good), "");
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  EXPECT_NE(ErrorOf(flipped).find("checksum mismatch"), std::string::npos) << ErrorOf(flipped);
  EXPECT_NE(ErrorOf(good.substr(0, good.size() - 100)).find("truncated"), std::string::npos);
  EXPECT_NE(ErrorOf(good.substr(0, 10)).find("shorter than the 32-byte header"), std::string::npos);
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_NE(ErrorOf(magic).find("not a plcr model"), std::string::npos);
  std::string version = good;
  version[8] = 9;
  EXPECT_NE(ErrorOf(version).find("version 9 is not supported"), std::string::npos) << ErrorOf(version);
  EXPECT_NE(ErrorOf("").find("m.plcr"), std::string::npos);
}

TEST(ModelFile, BadFieldsBehindAValidChecksumNameTheByte) {
  std::string bytes = SerializeModel(SmallModel());
  // Node count sits after 17 + 51 + 54 doubles of skeleton and mean.
  const size_t node_count_at = 32 + 8 * (17 + 51 + 54);
  bytes[node_count_at + 3] = 0x7f;  // a huge count
  const uint32_t crc = Crc32(bytes.data() + 32, bytes.size() - 32);
  for (int i = 0; i < 4; ++i) bytes[24 + i] = static_cast<char>(crc >> (8 * i));
  const std::string error = ErrorOf(bytes);
  EXPECT_NE(error.find("byte " + std::to_string(node_count_at)), std::string::npos) << error;
  EXPECT_NE(error.find("node count"), std::string::npos) << error;
}

TEST(ModelFile, UnknownLeafReasonIsRefused) {
  const PoseModel& model = SmallModel();
  std::string reason;
  for (const PoseTreeNode& node : model.nodes)
    if (node.children.empty()) {
      reason = std::string(Name(node.leaf_reason));
      break;
    }
  ASSERT_FALSE(reason.empty());
  std::string bytes = SerializeModel(model);
  // The first leaf's reason comes before the training options (which name max_depth too).
  const size_t at = bytes.find(reason, 32);
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'X';
  const uint32_t crc = Crc32(bytes.data() + 32, bytes.size() - 32);
  for (int i = 0; i < 4; ++i) bytes[24 + i] = static_cast<char>(crc >> (8 * i));
  const std::string error = ErrorOf(bytes);
  EXPECT_NE(error.find("leaf reason"), std::string::npos) << error;
  EXPECT_NE(error.find("unknown: 'X" + reason.substr(1) + "'"), std::string::npos) << error;
}

TEST(ModelFile, MissingFileAndDirectory) {
  test::TempDir dir;
  try {
    ReadModel(dir / "nope.plcr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  try {
    ReadModel(dir.path().string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
}

// A program that is not plcr (the Python module) names the bundled models' folders: the first that
// exists wins, else the last is named; $PLCR_MODEL_DIR still wins over them; no folders = beside the executable.
TEST(ModelFile, GivenBundledModelDirsAreSearchedInOrder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "models");
  WriteModel(SmallModel(), dir / "models/small.plcr");
  const char* env = std::getenv("PLCR_MODEL_DIR");
  const std::optional<std::string> saved = env ? std::optional<std::string>(env) : std::nullopt;
  unsetenv("PLCR_MODEL_DIR");
  const std::string beside_executable = BundledModelDir();
  SetBundledModelDirs({dir / "absent", dir / "models", dir / "other"});
  EXPECT_EQ(BundledModelDir(), dir / "models");
  EXPECT_EQ(BundledModelNames(), std::vector<std::string>{"small"});
  EXPECT_EQ(ResolveModelPath("small"), dir / "models/small.plcr");
  EXPECT_EQ(DefaultModelPath(), dir / "models/default.plcr");
  SetBundledModelDirs({dir / "absent", dir / "other"});
  EXPECT_EQ(BundledModelDir(), dir / "other");
  try {
    ResolveModelPath("small");
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("bundled in " + (dir / "other") + ": none"), std::string::npos) << e.what();
  }
  setenv("PLCR_MODEL_DIR", (dir / "models").c_str(), 1);
  EXPECT_EQ(BundledModelDir(), dir / "models");
  unsetenv("PLCR_MODEL_DIR");
  SetBundledModelDirs({});
  EXPECT_EQ(BundledModelDir(), beside_executable);
  if (saved) setenv("PLCR_MODEL_DIR", saved->c_str(), 1);
}

TEST(ModelFile, Crc32KnownValue) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);  // the standard check value
}

}  // namespace
}  // namespace plcr
