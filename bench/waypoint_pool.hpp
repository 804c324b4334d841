#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "planner/inversion.hpp"
#include "planner/so3.hpp"

namespace cubeplan::bench {

/// Waypoint sets for timing sample evaluations: the generator's straight line with each
/// position moved by N(0, 0.3² m²) per axis and each attitude turned by N(0, 0.3² rad²) per
/// axis, from a fixed seed. A benchmark cycles through them so the branch predictor and
/// the allocation fast path see varied inputs, as they do in the optimizer.
struct WaypointPool {
  std::vector<Eigen::Matrix3Xd> positions;
  std::vector<std::vector<Eigen::Matrix3d>> attitudes;

  WaypointPool(const planner::TrajectoryGenerator& gen, int count, std::uint64_t seed = 1)
      : positions(count), attitudes(count) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n;
    for (int s = 0; s < count; ++s) {
      gen.straightLineWaypoints(positions[s], attitudes[s]);
      for (Eigen::Index i = 0; i < positions[s].cols(); ++i) {
        positions[s].col(i) += 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
        attitudes[s][i] =
            attitudes[s][i] * planner::so3::exp(0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
      }
    }
  }
  std::size_t size() const { return positions.size(); }
};

}  // namespace cubeplan::bench
