// The layout tables of the keypoint readers: where each of plcr's 18 joints
// comes from in a detector's keypoints (BODY_25, COCO-18, COCO-17, HALPE_26,
// Human3.6M-17, MediaPipe-33, plcr's own 18; COCO-WholeBody-133 reads its body
// as COCO-17), and MapKeypoints, which applies them.
#include "io/keypoints.h"

#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <optional>

namespace plcr {
namespace {

// Where a plcr joint comes from: one keypoint (a), the point between two
// (a, b) at b_weight from a (0.5: the midpoint), or nothing (a = -1).
struct Source {
  int a = -1;
  int b = -1;
  double b_weight = 0.5;
};
// The primary source, and the one used when the primary is missing.
struct JointRule {
  Source primary;
  Source fallback;
};
using LayoutTable = std::array<JointRule, kNumJoints>;

constexpr JointRule Direct(int a) { return {{a, -1}, {}}; }
constexpr JointRule Mid(int a, int b) { return {{a, b}, {}}; }
constexpr JointRule None() { return {}; }
// The midpoint of a and b, else (when either is missing) c.
constexpr JointRule MidOr(int a, int b, int c) { return {{a, b}, {c, -1}}; }

// Rows in plcr joint order: waist, spine, chest, neck, head, head_top,
// r_shoulder, r_elbow, r_wrist, l_shoulder, l_elbow, l_wrist, r_hip, r_knee,
// r_ankle, l_hip, l_knee, l_ankle.

// BODY_25: 0 Nose, 1 Neck, 2 RShoulder, 3 RElbow, 4 RWrist, 5 LShoulder,
// 6 LElbow, 7 LWrist, 8 MidHip, 9 RHip, 10 RKnee, 11 RAnkle, 12 LHip,
// 13 LKnee, 14 LAnkle, 15 REye, 16 LEye, 17 REar, 18 LEar, 19-24 feet.
constexpr LayoutTable kBody25Table = {{
    {{8, -1}, {9, 12}},  // waist = MidHip, else the midpoint of RHip, LHip
    None(),
    None(),       // spine, chest
    Direct(1),    // neck = Neck
    Mid(17, 18),  // head = midpoint of the ears
    Mid(15, 16),  // head_top = midpoint of the eyes
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(14),
}};

// OpenPose COCO-18: 0 Nose, 1 Neck, 2 RShoulder, 3 RElbow, 4 RWrist,
// 5 LShoulder, 6 LElbow, 7 LWrist, 8 RHip, 9 RKnee, 10 RAnkle, 11 LHip,
// 12 LKnee, 13 LAnkle, 14 REye, 15 LEye, 16 REar, 17 LEar.
constexpr LayoutTable kCoco18Table = {{
    Mid(8, 11),  // waist = midpoint of the hips
    None(),
    None(),
    Direct(1),    // neck
    Mid(16, 17),  // head = ears
    Mid(14, 15),  // head_top = eyes
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(8),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
}};

// COCO-17: 0 nose, 1 left_eye, 2 right_eye, 3 left_ear, 4 right_ear,
// 5 left_shoulder, 6 right_shoulder, 7 left_elbow, 8 right_elbow,
// 9 left_wrist, 10 right_wrist, 11 left_hip, 12 right_hip, 13 left_knee,
// 14 right_knee, 15 left_ankle, 16 right_ankle.
constexpr LayoutTable kCoco17Table = {{
    Mid(11, 12),                         // waist = midpoint of the hips
    None(), None(), Mid(5, 6),           // neck = midpoint of the shoulders
    Mid(3, 4),                           // head = ears
    Mid(1, 2),                           // head_top = eyes
    Direct(6), Direct(8), Direct(10),    // right arm
    Direct(5), Direct(7), Direct(9),     // left arm
    Direct(12), Direct(14), Direct(16),  // right leg
    Direct(11), Direct(13), Direct(15),  // left leg
}};

// HALPE_26 (AlphaPose's Halpe body; RTMLib, Sports2D, Pose2Sim): 0 nose,
// 1 left_eye, 2 right_eye, 3 left_ear, 4 right_ear, 5-16 the COCO-17 body
// (shoulders, elbows, wrists, hips, knees, ankles; left, right), 17 head,
// 18 neck, 19 hip, 20-25 big toes, small toes, heels (left, right). The
// torso and head as COCO-17's (so that its learnt mapping fits: docs/formats.md);
// Halpe's own neck and hip only when a shoulder or a hip is missing.
constexpr LayoutTable kHalpe26Table = {{
    MidOr(11, 12, 19),  // waist = midpoint of the hips, else hip
    None(),
    None(),
    MidOr(5, 6, 18),  // neck = midpoint of the shoulders, else neck
    Mid(3, 4),        // head = ears
    Mid(1, 2),        // head_top = eyes
    Direct(6),
    Direct(8),
    Direct(10),
    Direct(5),
    Direct(7),
    Direct(9),
    Direct(12),
    Direct(14),
    Direct(16),
    Direct(11),
    Direct(13),
    Direct(15),
}};

// Human3.6M-17 (MMPose's h36m): 0 root (pelvis), 1 right_hip, 2 right_knee,
// 3 right_foot, 4 left_hip, 5 left_knee, 6 left_foot, 7 spine, 8 thorax,
// 9 neck_base (neck/nose), 10 head (its top), 11 left_shoulder,
// 12 left_elbow, 13 left_wrist, 14 right_shoulder, 15 right_elbow,
// 16 right_wrist. Motion-capture joints, as the h36m BVH rig (io/bvh.cc)
// takes them: thorax = the neck base, neck_base = the skull base, head = the
// top; chest on the spine-thorax bone at the rig's 0.3444.
constexpr LayoutTable kH36m17Table = {{
    Direct(0),             // waist = root
    Direct(7),             // spine
    {{7, 8, 0.3444}, {}},  // chest
    Direct(8),             // neck = thorax
    Direct(9),             // head = neck_base
    Direct(10),            // head_top = head
    Direct(14),
    Direct(15),
    Direct(16),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(1),
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
}};

// MediaPipe Pose (BlazePose, 33): 0 nose, 1-3 left eye (inner, centre,
// outer), 4-6 right eye, 7 left_ear, 8 right_ear, 9-10 mouth, 11
// left_shoulder, 12 right_shoulder, 13-14 elbows, 15-16 wrists, 17-22 hands,
// 23 left_hip, 24 right_hip, 25-26 knees, 27-28 ankles, 29-32 heels and feet.
// The torso and head as COCO-17's.
constexpr LayoutTable kMediapipe33Table = {{
    Mid(23, 24),  // waist = midpoint of the hips
    None(),
    None(),
    Mid(11, 12),  // neck = midpoint of the shoulders
    Mid(7, 8),    // head = ears
    Mid(2, 5),    // head_top = eye centres
    Direct(12),
    Direct(14),
    Direct(16),
    Direct(11),
    Direct(13),
    Direct(15),
    Direct(24),
    Direct(26),
    Direct(28),
    Direct(23),
    Direct(25),
    Direct(27),
}};

constexpr LayoutTable kPlcr18Table = {{
    Direct(0),
    Direct(1),
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(8),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(14),
    Direct(15),
    Direct(16),
    Direct(17),
}};

const LayoutTable& TableOf(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::kBody25: return kBody25Table;
    case KeypointLayout::kCoco18: return kCoco18Table;
    case KeypointLayout::kCoco17: return kCoco17Table;
    case KeypointLayout::kPlcr18: return kPlcr18Table;
    case KeypointLayout::kHalpe26: return kHalpe26Table;
    case KeypointLayout::kWholeBody133: return kCoco17Table;  // the body: COCO-17's first 17
    case KeypointLayout::kH36m17: return kH36m17Table;
    case KeypointLayout::kMediapipe33: return kMediapipe33Table;
  }
  PLCR_CHECK_MSG(false, "unknown keypoint layout");
  return kPlcr18Table;
}

// Keypoint k of a detector array, or nullopt when it is missing.
struct Point {
  Eigen::Vector2d xy;
  double confidence;
};
std::optional<Point> KeypointAt(const double* xyc, int k, double min_confidence) {
  const double x = xyc[3 * k], y = xyc[3 * k + 1], c = xyc[3 * k + 2];
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(c)) return std::nullopt;
  if (x == 0 && y == 0 && c == 0) return std::nullopt;  // OpenPose: not found
  if (c < min_confidence || c <= 0) return std::nullopt;
  return Point{{x, y}, c};
}

std::optional<Point> Evaluate(const Source& s, const double* xyc, double min_confidence) {
  if (s.a < 0) return std::nullopt;
  const std::optional<Point> a = KeypointAt(xyc, s.a, min_confidence);
  if (s.b < 0 || !a) return a;
  const std::optional<Point> b = KeypointAt(xyc, s.b, min_confidence);
  if (!b) return std::nullopt;
  return Point{(1 - s.b_weight) * a->xy + s.b_weight * b->xy, std::min(a->confidence, b->confidence)};
}

}  // namespace

int KeypointLayoutSize(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::kBody25: return 25;
    case KeypointLayout::kCoco18: return 18;
    case KeypointLayout::kCoco17: return 17;
    case KeypointLayout::kPlcr18: return kNumJoints;
    case KeypointLayout::kHalpe26: return 26;
    case KeypointLayout::kWholeBody133: return 133;
    case KeypointLayout::kH36m17: return 17;
    case KeypointLayout::kMediapipe33: return 33;
  }
  return 0;
}

Observation MapKeypoints(KeypointLayout layout, const double* xyc, int count, double min_confidence) {
  PLCR_CHECK_MSG(count == KeypointLayoutSize(layout),
                 fmt::format("{} keypoints for layout {}", count, KeypointLayoutName(layout)));
  const LayoutTable& table = TableOf(layout);
  Observation obs;
  obs.keypoints_in_image.setZero();
  obs.weights.setZero();
  for (int j = 0; j < kNumJoints; ++j) {
    std::optional<Point> p = Evaluate(table[j].primary, xyc, min_confidence);
    if (!p) p = Evaluate(table[j].fallback, xyc, min_confidence);
    if (!p) continue;
    obs.keypoints_in_image.col(j) = p->xy;
    obs.weights[j] = p->confidence;
  }
  return obs;
}

}  // namespace plcr
