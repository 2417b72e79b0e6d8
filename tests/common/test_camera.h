// A weak-perspective test camera: rotated by `elevation` about x after
// `azimuth` about y, image y growing downwards (the second row flipped; still
// orthonormal rows, the third completing a right-handed frame).
#pragma once

#include "reconstruct/camera.h"
#include "skeleton/observation.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <random>
#include <vector>

namespace plcr::test {

inline WeakPerspectiveCamera UprightCamera(double elevation, double azimuth, double scale,
                                           const Eigen::Vector2d& translation) {
  WeakPerspectiveCamera c;
  c.rotation =
      (Eigen::AngleAxisd(elevation, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  c.rotation.row(1) *= -1;
  c.rotation.row(2) = c.rotation.row(0).cross(c.rotation.row(1));
  c.scale = scale;
  c.translation = translation;
  return c;
}

// A synthetic walk of `frames` poses seen by UprightCamera(0.2, 0.6, 2.0,
// (320, 240)) (*camera), root-relative, with N(0, noise_px) pixels of noise on
// every coordinate; the motion and the noise from one generator seeded `seed`.
inline std::vector<Observation> NoisyWalk(int frames, double noise_px, uint64_t seed, WeakPerspectiveCamera* camera) {
  std::mt19937_64 rng(seed);
  const std::vector<JointPositions> walk = SyntheticMotion(SyntheticFamily::kWalk, frames, rng);
  *camera = UprightCamera(0.2, 0.6, 2.0, Eigen::Vector2d(320, 240));
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<Observation> out;
  for (const JointPositions& p : walk) {
    Observation o;
    o.keypoints_in_image = camera->Project(p.colwise() - Eigen::Vector3d(p.col(kWaist)));
    for (int l = 0; l < kNumJoints; ++l) o.keypoints_in_image.col(l) += Eigen::Vector2d(noise(rng), noise(rng));
    out.push_back(o);
  }
  return out;
}

}  // namespace plcr::test
