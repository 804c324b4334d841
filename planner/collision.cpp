#include "planner/collision.hpp"

#include "planner/errors.hpp"

namespace cubeplan::planner {

double CollisionQuery::contactMargin(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                                     double cap) const {
  requireNonNegative(cap, "cap");
  if (intersects(R, x, 0.0)) {
    return 0.0;
  }
  if (!intersects(R, x, cap)) {
    return cap;
  }
  // intersects(hi) and not intersects(lo): halve [lo, hi] to 10⁻⁷ m (intersects() is
  // monotone in the margin: a grown box contains the smaller one).
  constexpr double kTolerance = 1e-7;
  double lo = 0.0, hi = cap;
  for (int i = 0; i < 30 && hi - lo > kTolerance; ++i) {
    const double mid = 0.5 * (lo + hi);
    (intersects(R, x, mid) ? hi : lo) = mid;
  }
  return lo;
}

}  // namespace cubeplan::planner
