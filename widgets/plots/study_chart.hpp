#pragma once

#include <QString>
#include <QtCharts/QChart>
#include <string>
#include <vector>

/// Cost-against-effort charts of the planner study (paper Fig. 6).
namespace cubeplan::widgets {

/// One averaged curve: the mean cost after each iteration and the mean wall time at
/// which that iteration ended. Non-finite entries are not drawn.
struct CostCurve {
  std::string label;              ///< e.g. "N = 250"
  std::vector<double> iteration;  ///< 1-based
  std::vector<double> seconds;    ///< mean elapsed wall time, s
  std::vector<double> cost;       ///< mean (normalised) cost
};

enum class StudyAxis { Iteration, Runtime };

/// The curves against the iteration or the runtime (one series per curve, palette
/// colours in order), y axis titled `costTitle`, with `title`.
QChart* makeCostStudyChart(const std::vector<CostCurve>& curves, StudyAxis axis,
                           const QString& title, const QString& costTitle);

}  // namespace cubeplan::widgets
