#pragma once

#include <QMetaType>
#include <memory>
#include <string>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "planner/planning.hpp"
#include "planner/thrusters.hpp"
#include "scene/scenario.hpp"

/// The Qt-free values the planning widgets pass between threads and panels, and their
/// meta-type declarations (include this header, not only a forward declaration, wherever
/// one of them appears in a signal or slot).
namespace cubeplan::widgets {

/// What one finished run hands to the GUI: the plan, the scenario exactly as it was
/// planned (the snapshot taken by PlannerRunner::start) and the layout the plan's
/// actuator commands refer to.
struct PlanResult {
  scene::Scenario scenario;
  planner::Plan plan;
  planner::ThrusterLayout layout;
  std::vector<std::string> warnings;  ///< e.g. "obstacles[0].mesh: open surface"
  double elapsedSeconds = 0.0;        ///< wall time of the whole run, s
  /// Per point of plan.trajectory: the vehicle there is closer to an obstacle than
  /// constraints.clearance (negative clearance: it collides). Empty when no point is.
  std::vector<char> colliding;

  /// True when the plan meets every constraint (status planned, or a stopped run whose
  /// best sample is feasible).
  bool feasible() const { return !plan.trajectory.points.empty() && plan.violation <= 0.0; }
};

/// Registers the types the planning widgets send through queued signals
/// (CrossEntropyStatistics, std::shared_ptr<const IterationPaths>,
/// std::shared_ptr<const PlanResult>). Idempotent; PlannerRunner's and PlannerPanel's
/// constructors call it.
void registerPlanningMetaTypes();

}  // namespace cubeplan::widgets

Q_DECLARE_METATYPE(cubeplan::planner::CrossEntropyStatistics)
Q_DECLARE_METATYPE(std::shared_ptr<const cubeplan::planner::IterationPaths>)
Q_DECLARE_METATYPE(std::shared_ptr<const cubeplan::widgets::PlanResult>)
