#pragma once

#include <optional>
#include <stop_token>
#include <string>

#include "planner/cross_entropy.hpp"
#include "planner/problem.hpp"

/// Burn–coast planning for layouts that are neither single-axis with attitude control nor
/// fully actuated, such as VACCO (five valves, no ACS, rank B = 4: no force along body y,
/// torque about y coupled to force along x). Such a vehicle cannot follow an arbitrary
/// smooth path: the paper gives no method for it. This one is our own.
///
/// What the layout must offer (checked from B by burnCapabilities): a pure force along
/// one body axis a in both senses (VACCO: +z from the main valve, −z from the four canted
/// valves together) and pure torques in both senses about a and about a second principal
/// axis b ⟂ a (VACCO: z and x; torque about y is not pure, it needs force along x).
///
/// The method:
/// 1. Impulsive design. The cross-entropy optimizer samples the waypoint positions
///    p_1..p_m (z ∈ R^{3m}); the nodes are t_k = k T/(m+1). The translational dynamics
///    (HCW, constant gravity or none) are affine, so with its state-transition matrix Φ
///    the velocity changes Δv_0..Δv_{m+1} that pass through every waypoint at its node
///    and arrive at the goal position and velocity at T solve one linear system of size
///    3(m+2). Δv_0 is applied once the vehicle has turned from its start attitude
///    towards it, Δv_{m+1} so that its burn ends at T, the others at the nodes.
/// 2. Each Δv becomes a finite burn along ±a (the cheaper sense whose slew fits), and
///    between burns the vehicle coasts and turns, rest to rest, first about a and then
///    about b (single principal axes, so ω × Jω = 0), with a triangular rate profile
///    within the torque and rate bounds. Sample cost: the fuel (Σ thruster impulse) of
///    the burns and slews; a slew that does not fit between its burns, a speed above
///    v_max or a collision (vehicle bounded by its sphere, since the attitude is known
///    only at the burns) makes a sample infeasible.
/// 3. Realisation of the best sample: the commands are computed on a 0.1 s grid
///    (zero-order hold) while the full rigid-body equations are integrated (RK4, 0.05 s,
///    as `cubeplan-cli replay` does): slew and hold torques with gyroscopic and
///    gravity-gradient compensation plus attitude feedback to the planned attitude, burn
///    forces, each wrench allocated to the valves by bounded least squares with torque
///    weighted above force, so the applied wrench is exactly B u with 0 ≤ u ≤ u_max. A
///    Newton iteration on the Δv (Jacobian from the impulsive model) removes what finite
///    burns, the y-torque coupling and the disturbances change, until the simulated motion
///    passes the waypoints and reaches the goal to 1e-5 m and 1e-7 m/s. The plan is that
///    simulation, so its exported commands executed open loop reproduce it.
/// 4. The realised motion is checked again: the swept collision check with the real
///    attitude, speed, rate, field-of-view and sun keep-out cones, bounds.
///
/// Limits: the horizon is fixed (InvalidInput "horizon.free"); the start angular velocity
/// must be zero (InvalidInput "start.angular_velocity");
/// the goal attitude is free (whatever the last burn leaves); field-of-view and sun
/// keep-out cones are checked on the realised motion only, not steered by the optimizer.
namespace cubeplan::planner {

/// What the burn–coast method uses of a layout, found from B.
struct BurnCapabilities {
  int burnAxis = 2;  ///< body axis index (0 x, 1 y, 2 z) of the pure force
  int slewAxis = 0;  ///< second body axis of pure torque, ⟂ burnAxis
  /// Largest pure force along −a ([0]) and +a ([1]), N, and Σu per newton of it.
  double maxForce[2] = {0.0, 0.0};
  double fuelPerForce[2] = {0.0, 0.0};
  /// Largest pure torque in both senses about a ([0]) and b ([1]), N·m, and Σu per N·m.
  double maxTorque[2] = {0.0, 0.0};
  double fuelPerTorque[2] = {0.0, 0.0};
};

/// The capabilities, or nullopt with the reason in *why (when given).
std::optional<BurnCapabilities> burnCapabilities(const ThrusterLayout& layout,
                                                 std::string* why = nullptr);

/// Plans `problem` by the burn–coast method (see above). Same contract as plan():
/// InvalidInput for bad input, the observer sees every iteration, `stop` cancels.
Plan planBurnCoast(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer,
                   std::stop_token stop);

}  // namespace cubeplan::planner
