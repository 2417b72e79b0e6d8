#include "model/pose_model.h"

#include <gtest/gtest.h>

namespace plcr {
namespace {

TEST(LeafReason, NamesAreTheModelFilesTextAndReadBack) {
  const std::pair<LeafReason, const char*> expected[] = {{LeafReason::kNone, ""},
                                                         {LeafReason::kMaxDepth, "max_depth"},
                                                         {LeafReason::kMinChildSize, "min_child_size"},
                                                         {LeafReason::kMinNodeSize, "min_node_size"},
                                                         {LeafReason::kSubspaceCount, "subspace_count"}};
  std::string previous;
  for (const auto& [reason, name] : expected) {
    EXPECT_EQ(Name(reason), name);
    EXPECT_EQ(LeafReasonFromName(name), reason) << name;
    // The enum's order is the names' order (maps keyed by it print as by name).
    if (reason != LeafReason::kNone) {
      EXPECT_LT(previous, name);
    }
    previous = name;
  }
  EXPECT_FALSE(LeafReasonFromName("max depth").has_value());
  EXPECT_FALSE(LeafReasonFromName("MAX_DEPTH").has_value());
}

}  // namespace
}  // namespace plcr
