#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "planner/collision.hpp"
#include "planner/cross_entropy.hpp"
#include "planner/inversion.hpp"
#include "planner/local_descent.hpp"
#include "planner/metrics.hpp"
#include "planner/planned_motion.hpp"

/// The planning problem and its result, shared by every planning method: the spline
/// planners (planning.hpp: flatness for single-axis layouts, inversion for fully actuated
/// ones), burn-coast (burn_plan.hpp) and planar (planar.hpp). The methods include this
/// header, never each other; planning.hpp's plan() dispatches to them.
namespace cubeplan::planner {

/// A cone on a body axis: `sensor` (body) against `axis` (frame), half-angle in rad.
struct ConeConstraint {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double halfAngle = 0.5;
  Eigen::Vector3d sensor = Eigen::Vector3d::UnitX();

  bool operator==(const ConeConstraint&) const = default;
};

enum class CostModel {
  ThrustTorque,  ///< paper (39): ∫ (Σ thruster commands + ‖τ_ACS‖) dt  (= |u4| + ‖u_{1:3}‖)
  Fuel,          ///< ∫ ‖u‖₁ dt over the thrusters (total impulse, N·s)
  TimeFuel,      ///< ∫ (1 + λ‖u‖₁) dt = T + λ·fuel
};

struct PlanningConstraints {
  double maxSpeed = std::numeric_limits<double>::infinity();  ///< v_max, m/s (10)
  double maxRate = std::numeric_limits<double>::infinity();  ///< ‖ω‖ bound on top of the layout's
  double clearance = 0.0;  ///< extra distance to keep from every obstacle, m (11)
  std::optional<ConeConstraint> fieldOfView;  ///< axisᵀ R sensor ≥ cos β for all t (12)
  std::optional<ConeConstraint> keepOut;      ///< axisᵀ R sensor ≤ cos β for all t (sun)
  void validate() const;
};

/// A free horizon: the planner chooses T in [min, max], s.
struct HorizonRange {
  double min = 0.0;  ///< ≥ 0 (T is at least one control step in any case)
  double max = 0.0;  ///< ≥ min
};

/// How the optimizer's first distribution p_0 is made (docs/engine.md, Planning).
enum class SeedingMethod {
  None,     ///< the broad Gaussian around the straight line and its best bends (detours)
  RrtStar,  ///< plus one narrow component per collision-free RRT* path (geometric_seed.hpp)
};
const char* toString(SeedingMethod method);

struct SeedingSettings {
  SeedingMethod method = SeedingMethod::None;
  int iterations = 1500;  ///< RRT* iterations per path (the budget; never time), ≥ 1
  int paths = 1;          ///< RRT* runs, one component each, 1…16
  /// InvalidInput naming "planner.seeding_iterations" or "planner.seeding_paths".
  void validate() const;
};

struct PlanningProblem {
  Vehicle vehicle;
  Environment environment;
  ThrusterLayout layout = ThrusterLayout::acsPlusZ();
  BoundaryConditions boundary;
  bool goalAttitudeFree = true;  ///< fully actuated: hold the start attitude at the goal
  GeneratorOptions generator;    ///< horizon T, waypoints m, control step h
  /// Set: T is free in [min, max] and optimised with the waypoints, `generator.horizon`
  /// is the initial guess (within the range). T is always a whole number of control
  /// steps k·h, k ≥ 1 (every control interval is h long and the plan ends on the sample
  /// grid); the range must contain one. Unset: T = generator.horizon.
  std::optional<HorizonRange> freeHorizon;
  PlanningConstraints constraints;
  CostModel cost = CostModel::ThrustTorque;
  double lambda = 1.0;                              ///< weight of fuel in TimeFuel
  std::shared_ptr<const CollisionQuery> collision;  ///< null: no obstacles
  CrossEntropySettings optimizer;
  /// RrtStar: p_0 is a mixture of the broad Gaussian (weight 1/2) and, per RRT* path
  /// found, a component at the waypoints that follow the path, with the broad covariance
  /// scaled by 1/100 (weights 1/2 shared); no bends. Without obstacles as None; no path
  /// within the budget: the broad Gaussian alone. Spline planners only (not planar,
  /// not burn–coast: validate() names "planner.seeding").
  SeedingSettings seeding;
  /// The local descent from the optimizer's best sample (planner/local_descent.hpp):
  /// spline planners with a fixed horizon; maxSteps = 0 turns it off. validate() names
  /// "planner.descent_steps".
  DescentSettings descent;
  /// Standard deviation of the initial waypoint distribution, m (Algorithm 1 step 2); 0:
  /// half the larger of 0.5 m and the start–goal distance, so that the ±2σ region covers
  /// the workspace between and around them.
  double positionSpread = 0.0;
  /// Standard deviation of the initial distribution of each waypoint attitude's tangent
  /// coordinates δ (WaypointChart; θ on the air table), rad per axis.
  double attitudeSpread = 0.6;
  /// Air table: plan in the plane z = start z with pose (x, y, θ) (planner/planar.hpp);
  /// any layout that controls τ_z, f_x, f_y in both senses.
  bool planar = false;

  /// InvalidInput naming the field; for a free horizon "horizon.min", "horizon.max" or
  /// "horizon.duration" (the guess).
  void validate() const;
};

enum class PlanStatus { Planned, NoFeasiblePlan, Cancelled };
const char* toString(PlanStatus status);

/// How a plan was made, from the layout's actuation mode: Proposition 1 (SingleAxis),
/// dynamics inversion (FullyActuated) or burn–coast (Underactuated, planner/burn_plan.hpp);
/// Planar for PlanningProblem::planar (planner/planar.hpp).
enum class PlanMethod { Flatness, Inversion, BurnCoast, Planar };
const char* toString(PlanMethod method);

/// The result of planning: the best waypoints, their trajectory and controls.
struct Plan {
  PlanStatus status = PlanStatus::NoFeasiblePlan;
  PlanMethod method = PlanMethod::Flatness;
  /// With a free horizon: of the stages taken as one run (NoFeasible only when no stage
  /// found a feasible sample; Converged when the last stage converged).
  CrossEntropyStatus optimizerStatus = CrossEntropyStatus::NoFeasible;
  Eigen::Matrix3Xd waypoints;
  std::vector<Eigen::Matrix3d> waypointAttitudes;  ///< empty for BurnCoast
  /// The motion and its controls at any t of the whole plan, whatever the method: what
  /// exports, checks and views use. It starts at the start state and ends at the goal's
  /// (single-axis layouts: start slew, thrust phase, end slew; attitude_phases.hpp).
  /// Null when no plan was found.
  std::shared_ptr<const PlannedMotion> timeline;
  /// Flatness and Inversion only (null / empty for BurnCoast): the model of the thrust
  /// phase at the plan's horizon: options().horizon is T, the chosen one when the horizon
  /// is free. Without attitude phases (fully actuated) T is also metrics.duration and the
  /// time of the last trajectory point; with them the plan lasts t_s + T + t_e.
  std::shared_ptr<const TrajectoryGenerator> generator;
  /// Exact motion and controls of the thrust phase at local t ∈ [0, T] (refers to
  /// *generator; starts at timeline time t_s).
  Motion motion;
  /// The whole plan sampled at the control step h (states, body wrench, actuator
  /// commands), as timeline.
  SampledTrajectory trajectory;
  Metrics metrics;
  double cost = std::numeric_limits<double>::infinity();
  double violation = std::numeric_limits<double>::infinity();
  double minClearance = std::numeric_limits<double>::infinity();  ///< over the samples, m
  std::vector<CrossEntropyStatistics> iterations;
  int seedPaths = 0;            ///< RRT* paths that seeded p_0 (PlanningProblem::seeding)
  double seedingSeconds = 0.0;  ///< wall time of the RRT* runs and their fits
  /// The local descent (PlanningProblem::descent): its steps (0 when it did not run) and
  /// the optimizer's best cost it started from (+∞ when it did not run); `cost` is after it.
  int descentSteps = 0;
  double descentCostBefore = std::numeric_limits<double>::infinity();
  double descentSeconds = 0.0;  ///< its wall time
};

/// Throws InvalidInput "start.position" / "goal.position" when the vehicle at the start
/// pose, or at the goal position with `goalAttitude`, intersects an obstacle or is closer
/// to one than constraints.clearance.
void checkStartAndGoal(const PlanningProblem& problem, const Eigen::Matrix3d& goalAttitude);

/// The horizons a free-horizon plan may take: T_i = k·h for the whole k ≥ 1 with
/// min ≤ k·h ≤ max (i = 0 … size − 1, in increasing order).
class HorizonGrid {
 public:
  HorizonGrid(const HorizonRange& range, double step)
      : range_(range),
        step_(step),
        lo_(std::max(1.0, std::ceil(range.min / step - 1e-9))),
        hi_(std::floor(range.max / step + 1e-9)) {}

  bool empty() const { return !(hi_ >= lo_); }
  long size() const { return empty() ? 0 : static_cast<long>(hi_ - lo_) + 1; }
  /// k·h, kept within [min, max] against the tolerant rounding of the ends.
  double at(long i) const {
    return std::clamp((lo_ + static_cast<double>(i)) * step_, range_.min, range_.max);
  }
  /// The index of the grid horizon nearest to T.
  long indexOf(double T) const {
    return static_cast<long>(std::clamp(std::round(T / step_), lo_, hi_) - lo_);
  }

 private:
  HorizonRange range_;
  double step_;
  double lo_, hi_;  // whole numbers, as doubles
};

}  // namespace cubeplan::planner
