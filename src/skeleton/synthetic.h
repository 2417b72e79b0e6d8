// Synthetic poses with known ground truth, for tests and benchmarks: a rest
// skeleton posed by a few joint angles, and motion "families" (walk-like,
// jump-like, punch-like) sampled with a seed.
#pragma once

#include "skeleton/skeleton.h"

#include <cstdint>
#include <random>
#include <vector>

namespace plcr {

struct SyntheticPoseAngles {
  // Radians. Flexion: forward swing of a limb about the body's left axis.
  double r_hip_flex = 0, l_hip_flex = 0, r_knee_flex = 0, l_knee_flex = 0;
  double r_shoulder_flex = 0, l_shoulder_flex = 0, r_shoulder_abduct = 0.15, l_shoulder_abduct = 0.15;
  double r_elbow_flex = 0, l_elbow_flex = 0;
  double torso_lean = 0, torso_twist = 0;
  double heading = 0;  // rotation of the whole body about +y
};

// Joints in centimetres, waist at `root`, y up, facing +z at heading 0.
JointPositions SyntheticPose(const SyntheticPoseAngles& angles,
                             const Eigen::Vector3d& root = Eigen::Vector3d(0, 95, 0));

enum class SyntheticFamily { kWalk, kJump, kPunch };

// n poses of a family, phases and amplitudes drawn from rng, random heading.
std::vector<JointPositions> SyntheticMotion(SyntheticFamily family, int n, std::mt19937_64& rng);

}  // namespace plcr
