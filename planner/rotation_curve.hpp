#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

/// Attitude curves through waypoint rotations in exponential coordinates (paper §IV C,
/// eq. (34), with the corrected cubic coefficient of docs/engine.md, Corrections to the paper).
///
/// With Δ = T/(m+1) and t_i = iΔ, on segment i the curve is R(t_i + h) = R_i exp(r(h))
/// with body rate ω = dexp(−r) ṙ. Let L_i = log(R_iᵀ R_{i+1}) (R_{m+1} ≡ Rg):
/// - segments 0..m−1 are quadratic, r(h) = ω_i h + (L_i − Δ ω_i)/Δ² h², where ω_0 is
///   given and ω_{i+1} = dexp(−L_i) ṙ(Δ) is the rate reached at the end of segment i;
/// - the last segment is cubic, r(h) = ω_m h + c2 h² + c3 h³ with
///   c3 = (dexp⁻¹(−L) ω_g + ω_m)/Δ² − 2L/Δ³ and c2 = L/Δ² − ω_m/Δ − Δ c3, so that
///   r(Δ) = L and dexp(−L) ṙ(Δ) = ω_g.
/// R and ω are continuous at the knots; ω̇ generally jumps there.
namespace cubeplan::planner {

class RotationCurve {
 public:
  struct Sample {
    Eigen::Matrix3d R;
    Eigen::Vector3d omega;     // body angular velocity
    Eigen::Vector3d omegaDot;  // its time derivative
  };

  RotationCurve() = default;

  /// Fits the curve from (R0, w0) through the m waypoint rotations to (Rg, wg) over
  /// the horizon T. Storage is reused: refitting with the same m does not allocate.
  /// Rotations must be orthonormal with determinant +1 to within so3::kRotationTolerance (they are
  /// re-orthonormalised); throws InvalidInput naming "R0", "w0", "waypoints", "Rg",
  /// "wg" or "horizon".
  void fit(const Eigen::Matrix3d& R0, const Eigen::Vector3d& w0,
           const std::vector<Eigen::Matrix3d>& waypoints, const Eigen::Matrix3d& Rg,
           const Eigen::Vector3d& wg, double T);
  /// Same, with `count` waypoints given as quaternions (normalised first; they must
  /// be finite and non-zero).
  void fit(const Eigen::Matrix3d& R0, const Eigen::Vector3d& w0,
           const Eigen::Quaterniond* waypoints, int count, const Eigen::Matrix3d& Rg,
           const Eigen::Vector3d& wg, double T);

  /// Sample at time t; times outside [0, T] extrapolate the first/last segment.
  Sample eval(double t) const;
  /// Sample at local time h ∈ [0, Δ] of the given segment.
  Sample evalInSegment(int segment, double h) const;

  /// Same convention as PositionCurve::segmentAt: clamped, interior knots belong to
  /// the later segment, t = T to the last one.
  int segmentAt(double t) const;
  int segmentCount() const { return static_cast<int>(segments_.size()); }
  double segmentDuration() const { return delta_; }
  double horizon() const { return horizon_; }

 private:
  struct Segment {
    Eigen::Matrix3d R;   // rotation at the segment start
    Eigen::Vector3d c1;  // r(h) = c1 h + c2 h² + c3 h³
    Eigen::Vector3d c2;
    Eigen::Vector3d c3;
  };

  // Computes the coefficients once segments_[i].R holds R_i for i = 0..m.
  void build(const Eigen::Vector3d& w0, const Eigen::Matrix3d& Rg, const Eigen::Vector3d& wg);

  std::vector<Segment> segments_;
  double delta_ = 0.0;
  double horizon_ = 0.0;
};

}  // namespace cubeplan::planner
