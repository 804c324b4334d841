#pragma once

#include <Eigen/Core>
#include <vector>

/// Piecewise-polynomial position curves through waypoints (paper §IV A–B).
///
/// The horizon T is split into m + 1 segments of duration Δ = T/(m+1) with knots
/// t_i = iΔ. The curve starts at (x0, v0), passes through the waypoints x_1..x_m at
/// the interior knots and ends at (xg, vg).
/// - Continuity::C2 (fully actuated): a cubic on every segment, x, ẋ, ẍ continuous.
/// - Continuity::C3 (underactuated, differential flatness): a cubic on the first
///   segment and quartics on the others, x, ẋ, ẍ, x⃛ continuous.
/// Instead of the paper's sequential shooting recursion (26)–(33), whose conditioning
/// degrades with m, the equivalent square linear system is solved once per model, in
/// normalised local time s = h/Δ, giving a fixed linear map from the data
/// (x0, v0, x_1..x_m, xg, vg) to all segment coefficients.
namespace cubeplan::planner {

enum class Continuity { C2 = 2, C3 = 3 };

/// Index of the segment of `count` segments of duration `delta` (horizon = count·delta)
/// that contains t, clamped to [0, count − 1]: a time on an interior knot belongs to the
/// later segment, t ≥ horizon to the last one, NaN to the first. Robust to rounding in
/// t/delta at the knots.
int segmentIndex(double t, double delta, int count, double horizon);

/// Piecewise polynomial x(t) = Σ_j C_k(:, j) h^j on segment k, with local time
/// h = t − kΔ ∈ [0, Δ] and degree ≤ 4. Produced by PositionSplineModel::fit.
class PositionCurve {
 public:
  using Coefficients = Eigen::Matrix<double, 3, 5>;
  static constexpr int kMaxDerivative = 4;

  PositionCurve() = default;

  int segmentCount() const { return static_cast<int>(segments_.size()); }
  double segmentDuration() const { return delta_; }
  double horizon() const { return horizon_; }

  /// Index of the segment containing t, clamped to [0, segmentCount() − 1]. A time on
  /// an interior knot belongs to the later segment; t = T belongs to the last one.
  int segmentAt(double t) const;

  /// d^k x / dt^k at time t for k = derivative ∈ [0, 4]. Times outside [0, T]
  /// extrapolate the first or last segment's polynomial.
  Eigen::Vector3d eval(double t, int derivative = 0) const;

  /// Writes the derivatives of orders 0..upToDerivative (≤ 4) at local time h of the
  /// given segment to out[0..upToDerivative].
  void evalInSegment(int segment, double h, Eigen::Vector3d* out, int upToDerivative) const;

  /// Coefficients of the segment in powers h^0..h^4 (column j multiplies h^j).
  const Coefficients& coefficients(int segment) const;

 private:
  friend class PositionSplineModel;
  void requireSegment(int segment) const;

  std::vector<Coefficients> segments_;
  double delta_ = 0.0;
  double horizon_ = 0.0;
};

/// Precomputed interpolation map for a given (m, T, continuity); const member functions
/// are safe to call concurrently. fit() is one small dense product and does not allocate
/// when `out` is reused with the same segment count.
class PositionSplineModel {
 public:
  /// Throws InvalidInput("m") unless 0 ≤ m ≤ kMaxWaypoints, and InvalidInput("horizon")
  /// unless T is finite and positive.
  PositionSplineModel(int m, double T, Continuity continuity);

  static constexpr int kMaxWaypoints = 256;

  int waypointCount() const { return m_; }
  int segmentCount() const { return m_ + 1; }
  double horizon() const { return horizon_; }
  double segmentDuration() const { return delta_; }
  Continuity continuity() const { return continuity_; }

  /// Changes the horizon to T without refactorising: the interpolation system is solved
  /// once in normalised time, and the map for any T is that solution scaled by powers of
  /// Δ = T/(m+1) (a few hundred multiplications, no allocation). The result is bit for bit
  /// the map the constructor builds for T. Throws InvalidInput("horizon") like the
  /// constructor. Not safe while another thread uses this model.
  void setHorizon(double T);

  /// Fits the curve; waypoints is 3×m. Throws InvalidInput naming the field ("x0",
  /// "v0", "waypoints", "xg", "vg") for non-finite values or a wrong waypoint count.
  void fit(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
           const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints, const Eigen::Vector3d& xg,
           const Eigen::Vector3d& vg, PositionCurve& out) const;
  PositionCurve fit(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
                    const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints, const Eigen::Vector3d& xg,
                    const Eigen::Vector3d& vg) const;

 private:
  int m_;
  double horizon_;
  double delta_;
  Continuity continuity_;
  using Map = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // The same layout as map_, in normalised time (weights of the coefficients of s^j,
  // s = h/Δ, with the velocity data pre-multiplied by Δ): independent of T.
  Map normalized_;
  // Row j: data item j (x0, v0, x_1..x_m, xg, vg); columns 5k..5k+4: the weights of
  // that item in the coefficients of h^0..h^4 on segment k.
  Map map_;
};

}  // namespace cubeplan::planner
