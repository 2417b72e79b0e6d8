// Keypoint mapping files (io/mapping_file.h): round trip, the bundled ones,
// and errors naming the file and the field.
#include "io/mapping_file.h"

#include "util/error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <fstream>

namespace plcr {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseKeypointMapping(text, "m.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(MappingFile, RoundTripKeepsOffsetsToATenthOfAMillimetre) {
  KeypointMappingFile m;
  m.offsets.layout = "body25";
  m.offsets.offset_in_model[kNeck] = {0.123, -6.16, -1.004};
  m.offsets.offset_in_model[kRShoulder] = {-2.47, -1.77, -1.11};
  m.offsets.offset_in_model[kLShoulder] = {2.47, -1.77, -1.11};
  m.fit = {{"model", "abc"}, {"frames", 12}};
  test::TempDir dir;
  WriteKeypointMapping(dir / "m.json", m);
  const KeypointMappingFile back = ReadKeypointMapping(dir / "m.json");
  EXPECT_EQ(back.offsets.layout, "body25");
  for (int l = 0; l < kNumJoints; ++l)
    EXPECT_LT((back.offsets.offset_in_model[l] - m.offsets.offset_in_model[l]).cwiseAbs().maxCoeff(), 0.005 + 1e-12)
        << JointName(l);
  EXPECT_EQ(back.fit, m.fit);
  EXPECT_EQ(SerializeKeypointMapping(back), SerializeKeypointMapping(ReadKeypointMapping(dir / "m.json")));
}

TEST(MappingFile, ErrorsNameTheField) {
  const std::string head = R"({"format": "plcr keypoint mapping", "version": 1, "layout": "body25", )";
  EXPECT_NE(ErrorOf("[1]").find("m.json: expected a JSON object"), std::string::npos);
  EXPECT_NE(ErrorOf("{\"format\": 1").find("m.json: byte"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format": "x"})").find("format: expected"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format": "plcr keypoint mapping", "version": 2})").find("version: expected 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("offsets": {"nose": [0, 0, 0]}})").find("offsets.nose: not a joint name"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("offsets": {"r_elbow": [0, 0, 0]}})").find("offsets.r_elbow: this joint has no offset"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("offsets": {"neck": [0, 0]}})").find("offsets.neck: expected [x, y, z]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("offsets": {"neck": [0, "a", 0]}})").find("offsets.neck[1]: expected a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("offsets": {"neck": [0, 1000, 0]}})").find("offsets.neck[1]"), std::string::npos);
}

TEST(MappingFile, BundledMappingsReadAndResolveByLayout) {
  for (const std::string layout : {"body25", "coco18", "coco17"}) {
    const std::string path = BundledMappingPath(layout);
    ASSERT_FALSE(path.empty()) << layout;
    const KeypointMappingFile m = ReadKeypointMapping(path);
    EXPECT_EQ(m.offsets.layout, layout);
    EXPECT_FALSE(m.offsets.IsZero()) << layout;
    std::string used;
    EXPECT_TRUE(ResolveKeypointMapping("auto", layout, &used).has_value());
    EXPECT_EQ(used, path);
    EXPECT_FALSE(ResolveKeypointMapping("none", layout, &used).has_value());
    EXPECT_EQ(used, "");
  }
  // plcr's own 18 joints (a CSV) are the model's joints: no mapping.
  EXPECT_FALSE(ResolveKeypointMapping("auto", "plcr18", nullptr).has_value());
  try {
    ResolveKeypointMapping(BundledMappingPath("coco17"), "body25", nullptr);
    ADD_FAILURE() << "a coco17 mapping for body25 keypoints";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("is a mapping of coco17 keypoints, the keypoints are body25"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ResolveKeypointMapping("/nonexistent.json", "body25", nullptr), OptionError);
}

}  // namespace
}  // namespace plcr
