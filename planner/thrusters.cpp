#include "planner/thrusters.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "planner/allocation.hpp"
#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRankTolerance = 1e-9;        // relative to the largest singular value
constexpr double kReachTolerance = 1e-8;       // residual for a unit target wrench
constexpr double kAllocationTolerance = 1e-9;  // × (1 + ‖w‖)
constexpr double kAxisTolerance = 1e-9;

const char* const kRowNames[6] = {"torque about body x", "torque about body y",
                                  "torque about body z", "force along body x",
                                  "force along body y",  "force along body z"};

std::string thrusterField(std::size_t i, const char* member) {
  return "thrusters[" + std::to_string(i) + "]." + member;
}

// Joins "a", "b", "c" as "a, b and c".
std::string joinAnd(const std::vector<std::string>& parts) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) {
      out += i + 1 == parts.size() ? " and " : ", ";
    }
    out += parts[i];
  }
  return out;
}

// Whether two rows are proportional: sin of their angle, computed stably from the unit
// vectors u, v as ‖u − v‖‖u + v‖ / 2, is below the rank tolerance.
bool rowsDependent(const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b) {
  const Eigen::RowVectorXd u = a.normalized();
  const Eigen::RowVectorXd v = b.normalized();
  return 0.5 * (u - v).norm() * (u + v).norm() <= kRankTolerance;
}

}  // namespace

const char* toString(ActuationMode mode) {
  switch (mode) {
    case ActuationMode::SingleAxis:
      return "single_axis";
    case ActuationMode::FullyActuated:
      return "fully_actuated";
    case ActuationMode::Underactuated:
      return "underactuated";
  }
  return "underactuated";
}

ThrusterLayout::ThrusterLayout(std::string name, std::vector<Thruster> thrusters,
                               std::optional<AttitudeControl> acs, double maxRate)
    : name_(std::move(name)), thrusters_(std::move(thrusters)), acs_(acs), maxRate_(maxRate) {
  if (thrusters_.empty() && !acs_) {
    throw InvalidInput("thrusters", "a layout needs at least one thruster or attitude control");
  }
  for (std::size_t i = 0; i < thrusters_.size(); ++i) {
    Thruster& t = thrusters_[i];
    if (t.name.empty()) {
      throw InvalidInput(thrusterField(i, "name"), "must not be empty");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (thrusters_[j].name == t.name) {
        throw InvalidInput(
            thrusterField(i, "name"),
            "\"" + t.name + "\" is also the name of thrusters[" + std::to_string(j) + "]");
      }
    }
    if (!t.position.allFinite()) {
      throw InvalidInput(thrusterField(i, "position"), "must be finite");
    }
    if (!t.direction.allFinite()) {
      throw InvalidInput(thrusterField(i, "direction"), "must be finite");
    }
    const double norm = t.direction.norm();
    if (!(norm > 1e-12)) {
      throw InvalidInput(thrusterField(i, "direction"), "must be a non-zero vector");
    }
    t.direction /= norm;
    requirePositive(t.maxThrust, thrusterField(i, "max_thrust"));
    requireNonNegative(t.minThrust, thrusterField(i, "min_thrust"));
    if (t.minThrust > t.maxThrust) {
      throw InvalidInput(thrusterField(i, "min_thrust"), "must not exceed max_thrust");
    }
  }
  if (acs_) {
    requirePositive(acs_->maxTorque, "acs.max_torque");
    requirePositive(acs_->maxRate, "acs.max_rate");
  }
  if (std::isnan(maxRate) || !(maxRate > 0.0)) {
    throw InvalidInput("max_rate", "must be positive (or +infinity)");
  }
  if (acs_) {
    maxRate_ = acs_->maxRate;
  }
  analyse();
}

void ThrusterLayout::analyse() {
  const auto nT = static_cast<Eigen::Index>(thrusters_.size());
  const Eigen::Index n = nT + (acs_ ? 3 : 0);
  B_.setZero(6, n);
  lower_.resize(n);
  upper_.resize(n);
  for (Eigen::Index i = 0; i < nT; ++i) {
    const Thruster& t = thrusters_[static_cast<std::size_t>(i)];
    B_.col(i).head<3>() = t.position.cross(t.direction);
    B_.col(i).tail<3>() = t.direction;
    lower_[i] = 0.0;
    upper_[i] = t.maxThrust;
  }
  if (acs_) {
    for (int k = 0; k < 3; ++k) {
      B_(k, nT + k) = 1.0;
      lower_[nT + k] = -acs_->maxTorque;
      upper_[nT + k] = acs_->maxTorque;
    }
  }

  // Rank and pseudo-inverse from one SVD. B is padded with zeros to a square matrix so
  // that the two-sided Jacobi SVD needs no QR preconditioner; the padding adds only zero
  // singular values and pinv([B 0; 0 0]) = [pinv(B) 0; 0 0].
  const Eigen::MatrixXd Bd = B_;
  const Eigen::Index N = std::max<Eigen::Index>(6, n);
  Eigen::MatrixXd square = Eigen::MatrixXd::Zero(N, N);
  square.topLeftCorner(6, n) = Bd;
  const Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner> svd(
      square, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double cutoff = kRankTolerance * s[0];
  Eigen::VectorXd sInv = Eigen::VectorXd::Zero(s.size());
  rank_ = 0;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (s[k] > cutoff) {
      sInv[k] = 1.0 / s[k];
      ++rank_;
    }
  }
  const Eigen::MatrixXd pinv =
      (svd.matrixV() * sInv.asDiagonal() * svd.matrixU().transpose()).topLeftCorner(n, 6);
  pinvT_ = pinv.transpose();
  // The wrenches B cannot produce: an orthonormal basis of range(B)⊥, the eigenvectors of
  // I − B B⁺ (a projector: eigenvalues 0 and 1) of eigenvalue 1. The fast path's
  // residual ‖B B⁺ w − w‖ is ‖Nᵀ w‖.
  const Eigen::Matrix<double, 6, 6> complement =
      Eigen::Matrix<double, 6, 6>::Identity() - B_ * pinv;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(
      0.5 * (complement + complement.transpose()));
  leftNull_.resize(6, 6 - rank_);
  for (int k = 0; k < 6 - rank_; ++k) {
    leftNull_.col(k) = eig.eigenvectors().col(5 - k);  // ascending: the ones come last
  }

  // The cone {B u | thrusters ≥ 0, ACS free}: which of ±e_k does it contain?
  Eigen::VectorXd coneLower = Eigen::VectorXd::Zero(n);
  coneLower.tail(n - nT).setConstant(-kInf);
  const Eigen::VectorXd coneUpper = Eigen::VectorXd::Constant(n, kInf);
  spans_ = true;
  for (int k = 0; k < 6; ++k) {
    for (int sense = 0; sense < 2; ++sense) {
      Eigen::VectorXd target = Eigen::VectorXd::Zero(6);
      target[k] = sense == 0 ? 1.0 : -1.0;
      const auto r = solveBoxLeastSquares(Bd, target, coneLower, coneUpper);
      const bool ok = r.residual <= kReachTolerance;
      reachable_[static_cast<std::size_t>(2 * k + sense)] = ok;
      spans_ = spans_ && ok;
    }
  }

  // A null vector with every thruster entry ≥ 1, if there is one.
  hasN0_ = false;
  if (nT > 0) {
    Eigen::VectorXd nullLower = coneLower;
    nullLower.head(nT).setOnes();
    const auto r = solveBoxLeastSquares(Bd, Eigen::VectorXd::Zero(6), nullLower, coneUpper);
    if (r.converged && r.residual <= 1e-12 * Bd.norm() * r.x.norm()) {
      n0_ = r.x;
      hasN0_ = true;
    }
  }

  // In-plane layouts: pairs of opposite columns, whose common thrust cancels.
  opposite_.clear();
  bool inPlane = !acs_.has_value() && nT > 0;
  for (const Thruster& t : thrusters_) {
    inPlane = inPlane && t.position.z() == 0.0 && t.direction.z() == 0.0;
  }
  if (inPlane) {
    std::vector<char> used(static_cast<std::size_t>(nT), 0);
    for (Eigen::Index i = 0; i < nT; ++i) {
      for (Eigen::Index j = i + 1; j < nT && !used[static_cast<std::size_t>(i)]; ++j) {
        if (!used[static_cast<std::size_t>(j)] &&
            (B_.col(i) + B_.col(j)).norm() <= 1e-12 * (1.0 + B_.col(i).norm())) {
          used[static_cast<std::size_t>(i)] = used[static_cast<std::size_t>(j)] = 1;
          opposite_.emplace_back(static_cast<int>(i), static_cast<int>(j));
        }
      }
    }
  }

  // Mode.
  bool singleAxis = acs_.has_value() && nT > 0;
  if (singleAxis) {
    axis_ = thrusters_.front().direction;
    for (const Thruster& t : thrusters_) {
      const bool parallel = std::abs(t.direction.dot(axis_)) >= 1.0 - kAxisTolerance;
      const bool torqueFree =
          t.position.cross(t.direction).norm() <= kAxisTolerance * (1.0 + t.position.norm());
      if (!parallel || !torqueFree) {
        singleAxis = false;
        break;
      }
      if (t.direction.dot(axis_) < 0.0) {
        bidirectional_ = true;
      }
    }
  }
  if (singleAxis) {
    mode_ = ActuationMode::SingleAxis;
    int plus = 0, minus = 0;
    for (const Thruster& t : thrusters_) {
      (t.direction.dot(axis_) > 0.0 ? plus : minus) += 1;
    }
    decoupled_ = plus <= 1 && minus <= 1;
  } else {
    axis_.setZero();
    bidirectional_ = false;
    mode_ = spans_ ? ActuationMode::FullyActuated : ActuationMode::Underactuated;
  }
  computeLimitations();
}

void ThrusterLayout::computeLimitations() {
  limitations_.clear();
  if (spans_) {
    return;
  }
  const Eigen::Index n = B_.cols();
  const auto nT = static_cast<Eigen::Index>(thrusters_.size());
  if (rank_ < 6) {
    limitations_.push_back("only " + std::to_string(rank_) +
                           " of the 6 wrench components can be commanded independently "
                           "(rank B = " +
                           std::to_string(rank_) + ")");
  }
  const double scale = B_.cwiseAbs().maxCoeff();
  std::array<bool, 6> zero{};
  for (int k = 0; k < 6; ++k) {
    zero[static_cast<std::size_t>(k)] = B_.row(k).cwiseAbs().maxCoeff() <= 1e-12 * scale;
    if (zero[static_cast<std::size_t>(k)]) {
      limitations_.push_back(std::string("no ") + kRowNames[k]);
    }
  }
  // Group the non-zero rows into classes of mutually proportional rows.
  std::array<int, 6> group{};
  group.fill(-1);
  std::vector<std::vector<int>> groups;
  for (int k = 0; k < 6; ++k) {
    if (zero[static_cast<std::size_t>(k)] || group[static_cast<std::size_t>(k)] >= 0) {
      continue;
    }
    group[static_cast<std::size_t>(k)] = static_cast<int>(groups.size());
    groups.push_back({k});
    for (int j = k + 1; j < 6; ++j) {
      if (!zero[static_cast<std::size_t>(j)] && group[static_cast<std::size_t>(j)] < 0 &&
          rowsDependent(B_.row(k), B_.row(j))) {
        group[static_cast<std::size_t>(j)] = group[static_cast<std::size_t>(k)];
        groups.back().push_back(j);
      }
    }
  }
  int explained = 0;
  for (int k = 0; k < 6; ++k) {
    explained += zero[static_cast<std::size_t>(k)] ? 1 : 0;
  }
  Eigen::VectorXd coneLower = Eigen::VectorXd::Zero(n);
  coneLower.tail(n - nT).setConstant(-kInf);
  const Eigen::VectorXd coneUpper = Eigen::VectorXd::Constant(n, kInf);
  const Eigen::MatrixXd Bd = B_;
  for (const auto& g : groups) {
    std::vector<std::string> names;
    std::vector<std::string> rows;
    for (int k : g) {
      names.emplace_back(kRowNames[k]);
      rows.push_back(std::to_string(k + 1));
    }
    if (g.size() > 1) {
      explained += static_cast<int>(g.size()) - 1;
      limitations_.push_back(joinAnd(names) + " are coupled (rows " + joinAnd(rows) +
                             " of B are dependent)");
    }
    // Every producible wrench has w_j = λ_j w_k on this group; test ±(Σ λ_j e_j).
    bool reach[2] = {false, false};
    const int k0 = g.front();
    if (g.size() == 1) {
      reach[0] = reachable_[static_cast<std::size_t>(2 * k0)];
      reach[1] = reachable_[static_cast<std::size_t>(2 * k0 + 1)];
    } else {
      Eigen::VectorXd v = Eigen::VectorXd::Zero(6);
      const double rr = B_.row(k0).squaredNorm();
      for (int j : g) {
        v[j] = B_.row(j).dot(B_.row(k0)) / rr;
      }
      v.normalize();
      for (int sense = 0; sense < 2; ++sense) {
        const Eigen::VectorXd target = sense == 0 ? v : Eigen::VectorXd(-v);
        reach[sense] =
            solveBoxLeastSquares(Bd, target, coneLower, coneUpper).residual <= kReachTolerance;
      }
    }
    if (reach[0] && reach[1]) {
      continue;
    }
    if (g.size() == 1) {
      const bool force = k0 >= 3;
      const char axis = "xyz"[k0 % 3];
      if (reach[0] || reach[1]) {
        const char* sign = reach[0] ? "+" : "-";
        limitations_.push_back(force ? std::string("force only along ") + sign + axis
                                     : std::string("torque about body ") + axis + " only in the " +
                                           (reach[0] ? "positive" : "negative") + " sense");
      } else {
        limitations_.push_back(std::string("no pure ") + kRowNames[k0] +
                               " (it always comes with other wrench components)");
      }
    } else {
      limitations_.push_back("the coupled combination of " + joinAnd(names) +
                             (reach[0] || reach[1]
                                  ? " can be produced in one sense only"
                                  : " cannot be produced without other wrench components"));
    }
  }
  if (6 - rank_ > explained) {
    limitations_.push_back(
        "some wrench components are linear combinations of several others (B has "
        "dependencies among three or more rows)");
  }
}

std::vector<std::string> ThrusterLayout::actuatorNames() const {
  std::vector<std::string> out;
  out.reserve(static_cast<std::size_t>(actuatorCount()));
  for (const Thruster& t : thrusters_) {
    out.push_back(t.name);
  }
  if (acs_) {
    out.insert(out.end(), {"acs_x", "acs_y", "acs_z"});
  }
  return out;
}

void ThrusterLayout::requireSingleAxis(const char* what) const {
  if (mode_ != ActuationMode::SingleAxis) {
    throw std::logic_error(std::string("ThrusterLayout::") + what + ": layout \"" + name_ +
                           "\" is not a single-axis layout");
  }
}

Eigen::Vector3d ThrusterLayout::thrustAxis() const {
  requireSingleAxis("thrustAxis");
  return axis_;
}

bool ThrusterLayout::bidirectional() const {
  requireSingleAxis("bidirectional");
  return bidirectional_;
}

double ThrusterLayout::maxAxialThrust(int sense) const {
  requireSingleAxis("maxAxialThrust");
  if (sense != 1 && sense != -1) {
    throw InvalidInput("sense", "must be +1 or -1");
  }
  double sum = 0.0;
  for (const Thruster& t : thrusters_) {
    if (t.direction.dot(axis_) * sense > 0.0) {
      sum += t.maxThrust;
    }
  }
  return sum;
}

double ThrusterLayout::minAxialThrust(int sense) const {
  requireSingleAxis("minAxialThrust");
  if (sense != 1 && sense != -1) {
    throw InvalidInput("sense", "must be +1 or -1");
  }
  double smallest = kInf;
  for (const Thruster& t : thrusters_) {
    if (t.direction.dot(axis_) * sense > 0.0) {
      smallest = std::min(smallest, t.minThrust);
    }
  }
  return smallest == kInf ? 0.0 : smallest;
}

void ThrusterLayout::keepOneSense(Eigen::Ref<Eigen::VectorXd> u) const {
  double plus = 0.0;
  double minus = 0.0;
  for (std::size_t i = 0; i < thrusters_.size(); ++i) {
    (thrusters_[i].direction.dot(axis_) > 0.0 ? plus : minus) += u[static_cast<Eigen::Index>(i)];
  }
  const double common = std::min(plus, minus);
  if (!(common > 0.0)) {
    return;
  }
  const double keepPlus = (plus - common) / plus;
  const double keepMinus = (minus - common) / minus;
  for (std::size_t i = 0; i < thrusters_.size(); ++i) {
    u[static_cast<Eigen::Index>(i)] *=
        thrusters_[i].direction.dot(axis_) > 0.0 ? keepPlus : keepMinus;
  }
}

ThrusterLayout::Allocation ThrusterLayout::allocate(const WrenchVector& wrench) const {
  Allocation out;
  out.u.resize(B_.cols());
  out.feasible = allocateInto(wrench, out.u, &out.residual);
  return out;
}

bool ThrusterLayout::allocateInto(const WrenchVector& wrench, Eigen::Ref<Eigen::VectorXd> u,
                                  double* residualOut) const {
  if (!wrench.allFinite()) {
    throw InvalidInput("wrench", "must be finite");
  }
  if (u.size() != B_.cols()) {
    throw InvalidInput("u", "must have one entry per actuator");
  }
  const double tolerance = kAllocationTolerance * (1.0 + wrench.norm());
  const auto nT = static_cast<Eigen::Index>(thrusters_.size());
  const Eigen::Index n = B_.cols();
  for (Eigen::Index i = 0; i < n; ++i) {  // u = B⁺ w as fixed-size dot products
    u[i] = pinvT_.col(i).dot(wrench);
  }
  if (hasN0_) {
    double c = 0.0;
    for (Eigen::Index i = 0; i < nT; ++i) {
      c = std::max(c, -u[i] / n0_[i]);
    }
    if (c > 0.0) {
      u += c * n0_;
      for (Eigen::Index i = 0; i < nT; ++i) {
        u[i] = std::max(u[i], 0.0);  // the binding entry, up to rounding
      }
    }
  }
  for (const auto& [i, j] : opposite_) {
    const double d = u[i] - u[j];  // B u depends on the difference only
    u[i] = std::max(d, 0.0);
    u[j] = std::max(-d, 0.0);
  }
  bool inBounds = true;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(u[i] >= lower_[i] && u[i] <= upper_[i])) {
      inBounds = false;
      break;
    }
  }
  // B u = B B⁺ w (the shifts along n0 and between opposite columns leave B u as it is),
  // so the residual is w's part outside range(B); with rank 6 it is zero.
  double fastResidual = 0.0;
  for (Eigen::Index k = 0; k < leftNull_.cols(); ++k) {  // fixed-size dot products
    const double c = leftNull_.col(k).dot(wrench);
    fastResidual += c * c;
  }
  fastResidual = std::sqrt(fastResidual);
  if (inBounds && fastResidual <= tolerance) {
    if (residualOut != nullptr) {
      *residualOut = fastResidual;
    }
    return true;
  }
  if (decoupled_ && fastResidual <= tolerance) {
    // Each channel is a single actuator: the only exact allocation is out of bounds.
    // Report the closest allocation within the bounds and its residual.
    for (Eigen::Index i = 0; i < n; ++i) {
      u[i] = std::clamp(u[i], lower_[i], upper_[i]);
    }
    const double residual = (B_ * u - wrench).norm();
    if (residualOut != nullptr) {
      *residualOut = residual;
    }
    return residual <= tolerance;
  }
  const Eigen::MatrixXd Bd = B_;
  auto r = solveBoxLeastSquares(Bd, wrench, lower_, upper_);
  u = r.x;
  if (mode_ == ActuationMode::SingleAxis && bidirectional_) {
    keepOneSense(u);
  }
  const double residual = (B_ * u - wrench).norm();
  if (residualOut != nullptr) {
    *residualOut = residual;
  }
  return residual <= tolerance;
}

ThrusterLayout ThrusterLayout::acsPlusZ() {
  std::vector<Thruster> t{{"thruster_z", {0.0, 0.0, -0.15}, {0.0, 0.0, 1.0}, 0.05, 0.0}};
  return ThrusterLayout("ACS+Z", std::move(t), AttitudeControl{1e-3, 0.5});
}

ThrusterLayout ThrusterLayout::acsPlusMinusX() {
  std::vector<Thruster> t{{"thruster_px", {-0.05, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.05, 0.0},
                          {"thruster_mx", {0.05, 0.0, 0.0}, {-1.0, 0.0, 0.0}, 0.05, 0.0}};
  return ThrusterLayout("ACS+-X", std::move(t), AttitudeControl{1e-3, 0.5});
}

ThrusterLayout ThrusterLayout::vacco() {
  const double alpha = 15.0 * std::numbers::pi / 180.0;
  const double c = std::cos(alpha);
  const double s = std::sin(alpha);
  const double rx = 0.04;
  const double ry = 0.04;
  const double rz = 0.15;
  const double f = 0.01;
  std::vector<Thruster> t{{"valve1", {rx, ry, -rz}, {-c, 0.0, -s}, f, 0.0},
                          {"valve2", {-rx, ry, -rz}, {c, 0.0, -s}, f, 0.0},
                          {"valve3", {-rx, -ry, -rz}, {c, 0.0, -s}, f, 0.0},
                          {"valve4", {rx, -ry, -rz}, {-c, 0.0, -s}, f, 0.0},
                          {"valve5", {0.0, 0.0, -rz}, {0.0, 0.0, 1.0}, f, 0.0}};
  return ThrusterLayout("VACCO", std::move(t), std::nullopt, 0.5);
}

ThrusterLayout ThrusterLayout::t10() {
  const double a = 0.04;
  const double h = 0.1;
  const double half = 0.05;
  const double f = 0.02;
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  std::vector<Thruster> t{{"t1", {0.0, 0.0, -0.15}, ez, f, 0.0},
                          {"t2", {0.0, 0.0, 0.15}, -ez, f, 0.0}};
  const Eigen::Vector3d normals[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                      -Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitY()};
  for (const Eigen::Vector3d& nrm : normals) {
    const Eigen::Vector3d tangent = ez.cross(nrm);
    const int k = static_cast<int>(t.size()) + 1;
    t.push_back({"t" + std::to_string(k), half * nrm + a * tangent + h * ez, -nrm, f, 0.0});
    t.push_back({"t" + std::to_string(k + 1), half * nrm - a * tangent - h * ez, -nrm, f, 0.0});
  }
  return ThrusterLayout("T10", std::move(t), std::nullopt, 0.5);
}

ThrusterLayout ThrusterLayout::airTable() {
  const double fmax = 0.01;
  const double fmin = 0.001;
  const double a = 0.06;  // lever arm of the x fans
  const double b = 0.05;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  std::vector<Thruster> t{
      {"fan_px_l", {-b, a, 0.0}, ex, fmax, fmin}, {"fan_px_r", {-b, -a, 0.0}, ex, fmax, fmin},
      {"fan_mx_l", {b, a, 0.0}, -ex, fmax, fmin}, {"fan_mx_r", {b, -a, 0.0}, -ex, fmax, fmin},
      {"fan_py", {0.0, -b, 0.0}, ey, fmax, fmin}, {"fan_my", {0.0, b, 0.0}, -ey, fmax, fmin}};
  return ThrusterLayout("AirTable-6", std::move(t), std::nullopt, 0.5);
}

Eigen::Matrix<double, 6, 1> wrenchOf(const ThrusterLayout& layout, const Eigen::VectorXd& u) {
  if (u.size() != layout.actuatorCount()) {
    throw InvalidInput("u", "has " + std::to_string(u.size()) + " entries but the layout has " +
                                std::to_string(layout.actuatorCount()) + " actuators");
  }
  return layout.B() * u;
}

}  // namespace cubeplan::planner
