#include "planner/constraints.hpp"

#include <algorithm>

namespace cubeplan::planner {

int countCollisions(const CollisionQuery& world, const SampledTrajectory& traj, double clearance,
                    double aMax, double alphaMax) {
  const double r = world.boundingRadius();
  const auto n = static_cast<int>(traj.points.size());
  int hits = 0;
  // Sweep radius of a block [k0, k1] tested at its middle sample c: every vehicle point
  // stays within s(‖v_c‖ + ‖ω_c‖r) + s²/2 (a_max + ω̇_max r) of its place at t_c, with
  // s = the longest time from t_c to the block's ends (plus half a sample gap at either
  // end, which the neighbouring blocks do not cover).
  auto test = [&](auto&& self, int k0, int k1) -> void {
    const int c = (k0 + k1) / 2;
    const TrajectoryPoint& p = traj.points[c];
    const double before = k0 > 0 ? 0.5 * (traj.points[k0].t - traj.points[k0 - 1].t) : 0.0;
    const double after = k1 < n - 1 ? 0.5 * (traj.points[k1 + 1].t - traj.points[k1].t) : 0.0;
    const double s = std::max(p.t - traj.points[k0].t + before, traj.points[k1].t - p.t + after);
    const double sweep =
        s * (p.state.v.norm() + p.state.w.norm() * r) + 0.5 * s * s * (aMax + alphaMax * r);
    if (!world.intersects(p.state.R, p.state.x, clearance + sweep)) {
      return;
    }
    if (k0 == k1) {
      ++hits;
      return;
    }
    self(self, k0, c);
    self(self, c + 1, k1);
  };
  constexpr int kBlock = 8;
  for (int k0 = 0; k0 < n; k0 += kBlock) {
    test(test, k0, std::min(n - 1, k0 + kBlock - 1));
  }
  return hits;
}
}  // namespace cubeplan::planner
