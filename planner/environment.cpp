#include "planner/environment.hpp"

#include <Eigen/Geometry>

#include <stdexcept>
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

Environment Environment::polyhedronGravity(std::shared_ptr<const PolyhedronGravity> field,
                                           const Eigen::Vector3d& spin, std::string body) {
  Environment e;
  e.model = Model::Polyhedron;
  e.body = std::move(body);
  e.gm = field ? field->gm() : 0.0;
  e.spin = spin;
  e.polyhedron = std::move(field);
  return e;
}

void Environment::validate(const char* prefix) const {
  const std::string p(prefix);
  if (model == Model::Polyhedron) {
    if (body.empty()) {
      throw InvalidInput(p + ".body", "must name the mesh obstacle whose gravity acts");
    }
    if (density != 0.0 && gm != 0.0) {
      throw InvalidInput(p + ".gm", "give the body's density or its gm, not both");
    }
    if (gm != 0.0) {
      requirePositive(gm, p + ".gm");
    } else if (density != 0.0) {
      requirePositive(density, p + ".density");
    } else {
      throw InvalidInput(p + ".density",
                         "is required for the model \"polyhedron\" (kg/m³), or give gm (m³/s²)");
    }
    for (int i = 0; i < 3; ++i) {
      requireFinite(spin[i], p + ".spin[" + std::to_string(i) + "]");
    }
  } else {
    const char* fields[] = {".body", ".density", ".gm", ".spin"};
    const bool set[] = {!body.empty(), density != 0.0, gm != 0.0, spin.squaredNorm() != 0.0};
    for (int i = 0; i < 4; ++i) {
      if (set[i]) {
        throw InvalidInput(p + fields[i], "applies only to the model \"polyhedron\"");
      }
    }
  }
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

namespace {
// The HCW force (linear in x and ẋ), for force() and each pair of forceDerivatives().
inline Eigen::Vector3d hcwForce(double w, const Eigen::Vector3d& x, const Eigen::Vector3d& v,
                                double mass) {
  return mass *
         Eigen::Vector3d(2.0 * w * v.z(), -w * w * x.y(), -2.0 * w * v.x() + 3.0 * w * w * x.z());
}
}  // namespace

Eigen::Vector3d Environment::force(const Eigen::Vector3d& x, const Eigen::Vector3d& v,
                                   double mass) const {
  switch (model) {
    case Model::Hcw:
      return hcwForce(orbitRate, x, v, mass);
    case Model::Gravity:
      return mass * gravity;
    case Model::None:
      return mass * (tilt - viscousFriction * v);
    case Model::Polyhedron: {
      if (!polyhedron) {
        throw InvalidInput("environment.body", "the polyhedron's field was not built");
      }
      const Eigen::Vector3d r = x - polyhedron->centerOfMass();
      return mass *
             (polyhedron->smoothAcceleration(x) - 2.0 * spin.cross(v) - spin.cross(spin.cross(r)));
    }
  }
  return Eigen::Vector3d::Zero();
}

void Environment::forceDerivatives(const Eigen::Vector3d* x, double mass,
                                   Eigen::Vector3d out[3]) const {
  if (model == Model::Hcw) {  // linear in (x, ẋ): the same map on each pair of derivatives
    for (int k = 0; k < 3; ++k) {
      out[k] = hcwForce(orbitRate, x[k], x[k + 1], mass);
    }
    return;
  }
  if (model != Model::Polyhedron) {
    out[0] = force(x[0], x[1], mass);
    out[1] = forceDerivative(x[1], x[2], mass);
    out[2] = forceDerivative(x[2], x[3], mass);
    return;
  }
  if (!polyhedron) {
    throw InvalidInput("environment.body", "the polyhedron's field was not built");
  }
  const SmoothGravity g = polyhedron->smooth(x[0]);
  const Eigen::Vector3d r = x[0] - polyhedron->centerOfMass();
  Eigen::Vector3d hvv;
  for (int i = 0; i < 3; ++i) {
    hvv[i] = x[1].dot(g.hessian[static_cast<std::size_t>(i)] * x[1]);
  }
  out[0] = mass * (g.acceleration - 2.0 * spin.cross(x[1]) - spin.cross(spin.cross(r)));
  out[1] = mass * (g.jacobian * x[1] - 2.0 * spin.cross(x[2]) - spin.cross(spin.cross(x[1])));
  out[2] = mass * (g.jacobian * x[2] + hvv - 2.0 * spin.cross(x[3]) - spin.cross(spin.cross(x[2])));
}

Eigen::Matrix<double, 7, 7> Environment::affineGenerator(double mass) const {
  if (!affine()) {
    throw std::logic_error(
        "Environment::affineGenerator: the polyhedron's force is not affine in (x, v)");
  }
  using Eigen::Vector3d;
  Eigen::Matrix<double, 7, 7> M = Eigen::Matrix<double, 7, 7>::Zero();
  M.block<3, 3>(0, 3).setIdentity();
  const Vector3d b = force(Vector3d::Zero(), Vector3d::Zero(), mass) / mass;
  for (int i = 0; i < 3; ++i) {
    M.block<3, 1>(3, i) = force(Vector3d::Unit(i), Vector3d::Zero(), mass) / mass - b;
    M.block<3, 1>(3, 3 + i) = force(Vector3d::Zero(), Vector3d::Unit(i), mass) / mass - b;
  }
  M.block<3, 1>(3, 6) = b;
  return M;
}

Eigen::Vector3d Environment::forceDerivative(const Eigen::Vector3d& xk, const Eigen::Vector3d& xk1,
                                             double mass) const {
  if (model == Model::Hcw) {
    return force(xk, xk1, mass);  // HCW is linear in (x, ẋ)
  }
  if (model == Model::None) {
    return -mass * viscousFriction * xk1;  // the tilt is constant
  }
  if (model == Model::Polyhedron) {
    throw std::logic_error(
        "Environment::forceDerivative: the polyhedron's force depends on "
        "the position; use forceDerivatives()");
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
    case Model::Polyhedron:
      return "polyhedron";
    case Model::None:
      break;
  }
  return "none";
}

}  // namespace cubeplan::planner
