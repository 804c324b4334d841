#pragma once

#include "planner/collision.hpp"
#include "planner/inversion.hpp"

namespace cubeplan::planner {

/// Conservative collision check of a sampled trajectory (the paper samples every h with
/// PQP; here the gaps between samples are covered too). Between samples, every vehicle
/// point stays within δ_k = (h/2)(‖v_k‖ + ‖ω_k‖r) + (h²/8)(a_max + ω̇_max r) of its
/// position at the nearest sample, where r is the vehicle's bounding radius and a_max,
/// ω̇_max bound the accelerations the layout can produce (its thrust and torque bounds
/// plus the external force). So when the vehicle grown by clearance + δ_k at every sample
/// touches nothing, the motion keeps at least `clearance` from every obstacle for all t,
/// provided the controls stay within the layout's bounds (which feasibility requires).
/// Coarse-to-fine: a block of samples is first tested as one pose grown by the block's
/// sweep, and split only when that test hits. Returns the number of intersecting samples.
int countCollisions(const CollisionQuery& world, const SampledTrajectory& trajectory,
                    double clearance, double maxLinearAcceleration, double maxAngularAcceleration);

}  // namespace cubeplan::planner
