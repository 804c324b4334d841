#pragma once

#include <QString>
#include <QtCharts/QChart>
#include <array>
#include <vector>

#include "scene/scenario.hpp"
#include "widgets/plots/plan_series.hpp"

/// The plan plots (paper Figs. 4, 5, 7, 9 and 6): Qt Charts built from a PlanSeries.
/// Every chart has a white background, axis titles with units and a legend; the caller
/// owns the returned chart (show it in a QChartView, or render it with renderChart()).
namespace cubeplan::widgets {

enum class PlotKind {
  Path,             ///< the path projected on two frame axes, start, goal, waypoints, obstacles
  Thrust,           ///< each thruster's command against time, N
  Torque,           ///< the ACS torque channels (or, without ACS, the control torque), N·m
  Velocity,         ///< velocity components (frame) and speed, m/s
  AngularVelocity,  ///< angular velocity components (body) and ‖ω‖, rad/s
  Convergence,      ///< best cost and elite threshold per optimizer iteration
};

/// Every kind, in the order above.
std::vector<PlotKind> allPlotKinds();
/// The kinds with something to draw for this plan: Thrust needs a thruster, Torque
/// series.hasTorque(), Convergence an iteration; Path, Velocity and AngularVelocity need
/// a trajectory.
std::vector<PlotKind> availablePlotKinds(const PlanSeries& series);

/// "Path", "Thrust per thruster", "Torque", "Velocity", "Angular velocity", "Convergence".
QString plotTitle(PlotKind kind);
/// "path.png", "thrust.png", "torque.png", "velocity.png", "angular_velocity.png",
/// "convergence.png".
QString plotFileName(PlotKind kind);

/// The chart of one kind. With a scenario, its name is added to the title and the path
/// chart outlines its obstacles (boxes and spheres as their projection, meshes as the
/// section through the goal's depth). The Path chart is the first of makePathCharts().
QChart* makeChart(PlotKind kind, const PlanSeries& series,
                  const scene::Scenario* scenario = nullptr);

/// The two frame-axis planes the path is drawn in: both contain the axis along which the
/// start–goal displacement is largest (the path's largest extent when start = goal); the
/// first adds the remaining axis of larger path extent. Axes are 0 = x, 1 = y, 2 = z.
std::array<std::array<int, 2>, 2> pathProjections(const PlanSeries& series);

/// The path in the plane of frame axes (horizontal, vertical), with equal scales on both
/// axes (kept while the chart is resized): path, start, goal, waypoints, and the
/// scenario's obstacles when given. The view covers the path with a margin.
QChart* makePathChart(const PlanSeries& series, const scene::Scenario* scenario, int horizontal,
                      int vertical);

/// Both path charts of pathProjections(), for drawing side by side (caller owns them).
std::vector<QChart*> makePathCharts(const PlanSeries& series, const scene::Scenario* scenario);

}  // namespace cubeplan::widgets
