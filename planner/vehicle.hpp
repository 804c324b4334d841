#pragma once

#include <Eigen/Core>

namespace cubeplan::planner {

/// Rigid-body properties of the spacecraft. Defaults are the paper's Table 1:
/// a 0.1 × 0.1 × 0.3 m box (long axis = body z), 3 kg, J = diag(0.03, 0.03, 0.015).
struct Vehicle {
  double mass = 3.0;                           ///< kg
  Eigen::Vector3d inertia{0.03, 0.03, 0.015};  ///< principal moments Jx, Jy, Jz, kg·m²
  Eigen::Vector3d size{0.1, 0.1, 0.3};         ///< full box extents, m

  /// Throws InvalidInput naming `prefix + ".mass"`, `".inertia"` or `".size"` when a
  /// value is not finite or not positive, or when the principal moments violate the
  /// triangle inequality (no rigid body has them).
  void validate(const char* prefix = "vehicle") const;
  Eigen::Matrix3d inertiaMatrix() const { return inertia.asDiagonal(); }

  bool operator==(const Vehicle&) const = default;
};

}  // namespace cubeplan::planner
