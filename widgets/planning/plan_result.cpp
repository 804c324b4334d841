#include "widgets/planning/plan_result.hpp"

namespace cubeplan::widgets {

void registerPlanningMetaTypes() {
  qRegisterMetaType<planner::CrossEntropyStatistics>("cubeplan::planner::CrossEntropyStatistics");
  qRegisterMetaType<std::shared_ptr<const planner::IterationPaths>>(
      "std::shared_ptr<const cubeplan::planner::IterationPaths>");
  qRegisterMetaType<std::shared_ptr<const PlanResult>>(
      "std::shared_ptr<const cubeplan::widgets::PlanResult>");
}

}  // namespace cubeplan::widgets
