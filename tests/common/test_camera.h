// A weak-perspective test camera: rotated by `elevation` about x after
// `azimuth` about y, image y growing downwards (the second row flipped; still
// orthonormal rows, the third completing a right-handed frame).
#pragma once

#include "reconstruct/camera.h"

#include <Eigen/Geometry>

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

}  // namespace plcr::test
