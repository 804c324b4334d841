#include "planner/environment.hpp"

#include <Eigen/Geometry>

#include <string>

#include "planner/errors.hpp"

namespace cubeplan::planner {

Environment Environment::hcw(double rate) {
  Environment e;
  e.model = Model::Hcw;
  e.orbitRate = rate;
  return e;
}

Environment Environment::constantGravity(const Eigen::Vector3d& g) {
  Environment e;
  e.model = Model::Gravity;
  e.gravity = g;
  return e;
}

Environment Environment::none() {
  Environment e;
  e.model = Model::None;
  return e;
}

void Environment::validate(const char* prefix) const {
  const std::string p(prefix);
  if (model == Model::Hcw) {
    requirePositive(orbitRate, p + ".orbit_rate");
  }
  if (model == Model::Gravity) {
    for (int i = 0; i < 3; ++i) {
      requireFinite(gravity[i], p + ".gravity[" + std::to_string(i) + "]");
    }
  }
  requireNonNegative(viscousFriction, p + ".viscous_friction");
  for (int i = 0; i < 3; ++i) {
    requireFinite(tilt[i], p + ".tilt[" + std::to_string(i) + "]");
  }
  if (model != Model::None && viscousFriction != 0.0) {
    throw InvalidInput(p + ".viscous_friction", "applies only to the model \"none\" (air table)");
  }
  if (model != Model::None && tilt.squaredNorm() != 0.0) {
    throw InvalidInput(p + ".tilt", "applies only to the model \"none\" (air table)");
  }
}

Eigen::Vector3d Environment::force(const Eigen::Vector3d& x, const Eigen::Vector3d& v,
                                   double mass) const {
  switch (model) {
    case Model::Hcw: {
      const double w = orbitRate;
      return mass * Eigen::Vector3d(2.0 * w * v.z(), -w * w * x.y(),
                                    -2.0 * w * v.x() + 3.0 * w * w * x.z());
    }
    case Model::Gravity:
      return mass * gravity;
    case Model::None:
      return mass * (tilt - viscousFriction * v);
  }
  return Eigen::Vector3d::Zero();
}

Eigen::Vector3d Environment::forceDerivative(const Eigen::Vector3d& xk, const Eigen::Vector3d& xk1,
                                             double mass) const {
  if (model == Model::Hcw) {
    return force(xk, xk1, mass);  // HCW is linear in (x, ẋ)
  }
  if (model == Model::None) {
    return -mass * viscousFriction * xk1;  // the tilt is constant
  }
  return Eigen::Vector3d::Zero();  // constant
}

Eigen::Vector3d Environment::torque(const Eigen::Matrix3d& R,
                                    const Eigen::Vector3d& inertia) const {
  if (model != Model::Hcw) {
    return Eigen::Vector3d::Zero();
  }
  const Eigen::Vector3d n = R.transpose().col(2);  // radial direction in body axes
  return 3.0 * orbitRate * orbitRate * n.cross(inertia.cwiseProduct(n));
}

const char* Environment::modelName() const {
  switch (model) {
    case Model::Hcw:
      return "hcw";
    case Model::Gravity:
      return "gravity";
    case Model::None:
      break;
  }
  return "none";
}

}  // namespace cubeplan::planner
