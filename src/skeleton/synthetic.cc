#include "skeleton/synthetic.h"

#include <numbers>
#include <Eigen/Geometry>

#include <cmath>

namespace plcr {
namespace {

// Rotation about the body's left axis (+x): positive = forward swing of a
// limb hanging down (-y) towards +z.
Eigen::Matrix3d Flex(double angle) { return Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d AboutY(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d AboutZ(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

}  // namespace

JointPositions SyntheticPose(const SyntheticPoseAngles& a, const Eigen::Vector3d& root) {
  JointPositions j;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY(), down = -up;
  const Eigen::Matrix3d torso = AboutY(a.torso_twist) * Flex(-a.torso_lean);
  j.col(kWaist).setZero();
  j.col(kSpine) = j.col(kWaist) + torso * (12.0 * up);
  j.col(kChest) = j.col(kSpine) + torso * (20.0 * up);
  j.col(kNeck) = j.col(kChest) + torso * Eigen::Vector3d(0, 22.0, -2.0);
  j.col(kHead) = j.col(kNeck) + torso * Eigen::Vector3d(0, 8.0, 1.0);
  j.col(kHeadTop) = j.col(kHead) + torso * Eigen::Vector3d(0, 12.0, 6.0);
  j.col(kRShoulder) = j.col(kChest) + torso * Eigen::Vector3d(-18.0, 17.0, -3.0);
  j.col(kLShoulder) = j.col(kChest) + torso * Eigen::Vector3d(18.0, 17.0, -3.0);
  const Eigen::Matrix3d r_upper = torso * Flex(a.r_shoulder_flex) * AboutZ(-a.r_shoulder_abduct);
  const Eigen::Matrix3d l_upper = torso * Flex(a.l_shoulder_flex) * AboutZ(a.l_shoulder_abduct);
  j.col(kRElbow) = j.col(kRShoulder) + r_upper * (28.0 * down);
  j.col(kLElbow) = j.col(kLShoulder) + l_upper * (28.0 * down);
  j.col(kRWrist) = j.col(kRElbow) + r_upper * Flex(a.r_elbow_flex) * (25.0 * down);
  j.col(kLWrist) = j.col(kLElbow) + l_upper * Flex(a.l_elbow_flex) * (25.0 * down);
  j.col(kRHip) = j.col(kWaist) + Eigen::Vector3d(-9.0, -7.0, 0.0);
  j.col(kLHip) = j.col(kWaist) + Eigen::Vector3d(9.0, -7.0, 0.0);
  const Eigen::Matrix3d r_thigh = Flex(a.r_hip_flex), l_thigh = Flex(a.l_hip_flex);
  j.col(kRKnee) = j.col(kRHip) + r_thigh * (42.0 * down);
  j.col(kLKnee) = j.col(kLHip) + l_thigh * (42.0 * down);
  j.col(kRAnkle) = j.col(kRKnee) + r_thigh * Flex(-a.r_knee_flex) * (41.0 * down);
  j.col(kLAnkle) = j.col(kLKnee) + l_thigh * Flex(-a.l_knee_flex) * (41.0 * down);
  const Eigen::Matrix3d heading = AboutY(a.heading);
  return (heading * j).colwise() + root;
}

std::vector<JointPositions> SyntheticMotion(SyntheticFamily family, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> phase_dist(0.0, 2.0 * std::numbers::pi),
      heading_dist(0.0, 2.0 * std::numbers::pi);
  std::normal_distribution<double> jitter(0.0, 0.03);
  std::vector<JointPositions> poses;
  poses.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double t = phase_dist(rng);
    SyntheticPoseAngles a;
    switch (family) {
      case SyntheticFamily::kWalk:
        a.r_hip_flex = 0.45 * std::sin(t);
        a.l_hip_flex = -0.45 * std::sin(t);
        a.r_knee_flex = 0.6 * std::max(0.0, std::sin(t + 1.2));
        a.l_knee_flex = 0.6 * std::max(0.0, -std::sin(t + 1.2));
        a.r_shoulder_flex = -0.35 * std::sin(t);
        a.l_shoulder_flex = 0.35 * std::sin(t);
        a.r_elbow_flex = a.l_elbow_flex = 0.3;
        a.torso_twist = 0.1 * std::sin(t);
        break;
      case SyntheticFamily::kJump:
        a.r_hip_flex = a.l_hip_flex = 0.8 * (0.5 + 0.5 * std::sin(t));
        a.r_knee_flex = a.l_knee_flex = 1.4 * (0.5 + 0.5 * std::sin(t));
        a.r_shoulder_flex = a.l_shoulder_flex = 2.2 * (0.5 - 0.5 * std::sin(t)) - 0.4;
        a.torso_lean = 0.4 * (0.5 + 0.5 * std::sin(t));
        break;
      case SyntheticFamily::kPunch:
        a.r_shoulder_flex = 1.5 * (0.5 + 0.5 * std::sin(t));
        a.l_shoulder_flex = 1.5 * (0.5 - 0.5 * std::sin(t));
        a.r_elbow_flex = 2.0 - 1.9 * (0.5 + 0.5 * std::sin(t));
        a.l_elbow_flex = 2.0 - 1.9 * (0.5 - 0.5 * std::sin(t));
        a.r_hip_flex = a.l_hip_flex = 0.2;
        a.r_knee_flex = a.l_knee_flex = 0.3;
        a.torso_twist = 0.3 * std::sin(t);
        break;
    }
    a.r_hip_flex += jitter(rng);
    a.l_hip_flex += jitter(rng);
    a.r_shoulder_flex += jitter(rng);
    a.l_shoulder_flex += jitter(rng);
    a.r_elbow_flex += jitter(rng);
    a.l_elbow_flex += jitter(rng);
    a.heading = heading_dist(rng);
    poses.push_back(SyntheticPose(a));
  }
  return poses;
}

}  // namespace plcr
