#include "widgets/plots/plan_charts.hpp"

#include <QPen>
#include <QtCharts/QLegend>
#include <QtCharts/QLegendMarker>
#include <QtCharts/QLogValueAxis>
#include <QtCharts/QScatterSeries>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "widgets/plots/chart_style.hpp"
#include "widgets/plots/outline.hpp"

namespace cubeplan::widgets {

namespace {

const char* const kAxisNames[3] = {"x", "y", "z"};

QString withScenario(const QString& title, const scene::Scenario* scenario) {
  if (scenario == nullptr || scenario->name.empty()) {
    return title;
  }
  return title + QStringLiteral(" — ") + QString::fromStdString(scenario->name);
}

std::vector<double> row(const Eigen::MatrixXd& m, int r) {
  std::vector<double> v(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index k = 0; k < m.cols(); ++k) {
    v[static_cast<std::size_t>(k)] = m(r, k);
  }
  return v;
}

std::vector<double> columnNorms(const Eigen::Matrix3Xd& m) {
  std::vector<double> v(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index k = 0; k < m.cols(); ++k) {
    v[static_cast<std::size_t>(k)] = m.col(k).norm();
  }
  return v;
}

void minMax(std::span<const double> v, double& lo, double& hi) {
  for (double x : v) {
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
}

// A chart of series against time: `rows` named series (colours from the palette), and
// optionally a black norm series.
struct TimeSeries {
  QString name;
  std::vector<double> values;
  QColor color;
  double width = 2.0;
};

QChart* timeChart(const QString& title, const QString& yTitle, const PlanSeries& s,
                  const std::vector<TimeSeries>& series) {
  QChart* chart = styledChart(title);
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const TimeSeries& ts : series) {
    addLineSeries(chart, ts.name, s.t, ts.values, ts.color, ts.width);
    minMax(ts.values, lo, hi);
  }
  QCategoryAxis* ax = styledValueAxis(QStringLiteral("time [s]"));
  const double t0 = s.t.empty() ? 0.0 : s.t.front();
  const double t1 = s.t.empty() ? 1.0 : s.t.back();
  setPaddedRange(ax, t0, t1, 0.0);
  QCategoryAxis* ay = styledValueAxis(yTitle);
  if (series.empty() || !std::isfinite(lo)) {
    lo = 0.0;
    hi = 1.0;
  }
  setPaddedRange(ay, lo, hi);
  attachToAllSeries(chart, ax, Qt::AlignBottom);
  attachToAllSeries(chart, ay, Qt::AlignLeft);
  return chart;
}

std::vector<TimeSeries> componentsAndNorm(const Eigen::Matrix3Xd& m, const QString& normName) {
  std::vector<TimeSeries> out;
  for (int i = 0; i < 3; ++i) {
    out.push_back({QString::fromLatin1(kAxisNames[i]), row(m, i), seriesColor(i)});
  }
  out.push_back({normName, columnNorms(m), Qt::black, 2.5});
  return out;
}

QChart* thrustChart(const PlanSeries& s, const scene::Scenario* scenario) {
  std::vector<TimeSeries> series;
  for (int i = 0; i < s.thrusterCount && i < s.commands.rows(); ++i) {
    series.push_back(
        {QString::fromStdString(s.actuatorNames[i]), row(s.commands, i), seriesColor(i)});
  }
  return timeChart(withScenario(plotTitle(PlotKind::Thrust), scenario),
                   QStringLiteral("thrust [N]"), s, series);
}

QChart* torqueChart(const PlanSeries& s, const scene::Scenario* scenario) {
  std::vector<TimeSeries> series;
  QString yTitle;
  if (s.hasAcs()) {
    for (int i = s.thrusterCount; i < s.commands.rows(); ++i) {
      series.push_back({QString::fromStdString(s.actuatorNames[i]), row(s.commands, i),
                        seriesColor(i - s.thrusterCount)});
    }
    yTitle = QStringLiteral("ACS torque [N·m] (body axes)");
  } else {
    for (int i = 0; i < 3; ++i) {
      series.push_back({QString::fromLatin1(kAxisNames[i]), row(s.torque, i), seriesColor(i)});
    }
    yTitle = QStringLiteral("control torque from the thrusters [N·m] (body axes)");
  }
  return timeChart(withScenario(plotTitle(PlotKind::Torque), scenario), yTitle, s, series);
}

QString costTitle(const scene::Scenario* scenario) {
  if (scenario == nullptr) {
    return QStringLiteral("cost");
  }
  switch (scenario->cost.model) {
    case planner::CostModel::ThrustTorque:
      return QStringLiteral("cost ∫(Σ thrust + ‖τ_ACS‖) dt (39)");
    case planner::CostModel::Fuel:
      return QStringLiteral("fuel cost ∫ Σ thrust dt [N·s]");
    case planner::CostModel::TimeFuel:
      return QStringLiteral("cost T + λ·fuel (λ = %1)").arg(scenario->cost.lambda, 0, 'g', 3);
  }
  return QStringLiteral("cost");
}

QScatterSeries* addMarkers(QChart* chart, const QString& name, const std::vector<QPointF>& points,
                           const QColor& color, QScatterSeries::MarkerShape shape, double size) {
  auto* s = new QScatterSeries;
  s->setName(name);
  s->setMarkerShape(shape);
  s->setMarkerSize(size);
  s->setColor(color);
  s->setBorderColor(Qt::black);
  for (const QPointF& p : points) {
    s->append(p);
  }
  chart->addSeries(s);
  return s;
}

QChart* convergenceChart(const PlanSeries& s, const scene::Scenario* scenario) {
  QChart* chart = styledChart(withScenario(plotTitle(PlotKind::Convergence), scenario));
  std::vector<double> it, best, elite;
  std::vector<QPointF> fallback;
  for (const planner::CrossEntropyStatistics& st : s.iterations) {
    it.push_back(st.iteration + 1.0);
    best.push_back(st.bestCost);
    elite.push_back(st.eliteThreshold);
    if (st.infeasible && std::isfinite(st.eliteThreshold)) {
      fallback.emplace_back(st.iteration + 1.0, st.eliteThreshold);
    }
  }
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  minMax(best, lo, hi);
  minMax(elite, lo, hi);
  QLineSeries* bestSeries =
      addLineSeries(chart, QStringLiteral("best cost so far"), it, best, seriesColor(0), 2.5);
  bestSeries->setPointsVisible(true);
  addLineSeries(chart, QStringLiteral("elite threshold γ (worst elite sample)"), it, elite,
                seriesColor(1), 2.0, Qt::DashLine);
  if (!fallback.empty()) {
    QScatterSeries* f = addMarkers(
        chart, QStringLiteral("too few feasible samples: elite filled with the least violating"),
        fallback, Qt::white, QScatterSeries::MarkerShapeCircle, 9.0);
    f->setBorderColor(seriesColor(1));
  }
  QCategoryAxis* ax = styledValueAxis(QStringLiteral("iteration"));
  const double n = std::max<double>(1.0, static_cast<double>(it.size()));
  setAxisTicks(ax, 0.5, n + 0.5, std::max(1.0, niceTickInterval(n, 10.0)));
  attachToAllSeries(chart, ax, Qt::AlignBottom);
  const QString yTitle = costTitle(scenario);
  if (std::isfinite(lo) && lo > 0.0 && hi / lo > 20.0) {
    auto* ay = new QLogValueAxis;
    ay->setTitleText(yTitle + QStringLiteral(", log scale"));
    ay->setTitleFont(ax->titleFont());
    ay->setTitleBrush(Qt::black);
    ay->setLabelsFont(ax->labelsFont());
    ay->setLabelsColor(Qt::black);
    ay->setLabelFormat("%g");
    ay->setGridLinePen(ax->gridLinePen());
    ay->setLinePen(ax->linePen());
    ay->setRange(lo / 1.2, hi * 1.2);
    attachToAllSeries(chart, ay, Qt::AlignLeft);
  } else {
    QCategoryAxis* ay = styledValueAxis(yTitle);
    setPaddedRange(ay, std::isfinite(lo) ? lo : 0.0, std::isfinite(hi) ? hi : 1.0);
    attachToAllSeries(chart, ay, Qt::AlignLeft);
  }
  return chart;
}

// Keeps one metre equally long on both axes of a path chart: whenever the plot area
// changes, the ranges are widened (about the centre of `data`) to its aspect ratio.
void keepEqualAspect(QChart* chart, QCategoryAxis* ax, QCategoryAxis* ay, QRectF data) {
  auto busy = std::make_shared<bool>(false);
  auto apply = [ax, ay, data, busy](const QRectF& area) {
    if (*busy || area.width() < 20.0 || area.height() < 20.0) {
      return;
    }
    *busy = true;
    const double scale = std::max(data.width() / area.width(), data.height() / area.height());
    const double w = scale * area.width();
    const double h = scale * area.height();
    const QPointF c = data.center();
    const double step = niceTickInterval(std::max(w, h), 8.0);
    setAxisTicks(ax, c.x() - 0.5 * w, c.x() + 0.5 * w, step);
    setAxisTicks(ay, c.y() - 0.5 * h, c.y() + 0.5 * h, step);
    *busy = false;
  };
  QObject::connect(chart, &QChart::plotAreaChanged, chart, apply);
  const double step = niceTickInterval(std::max(data.width(), data.height()), 8.0);
  setAxisTicks(ax, data.left(), data.right(), step);
  setAxisTicks(ay, data.top(), data.bottom(), step);
}

}  // namespace

std::vector<PlotKind> allPlotKinds() {
  return {PlotKind::Path,     PlotKind::Thrust,          PlotKind::Torque,
          PlotKind::Velocity, PlotKind::AngularVelocity, PlotKind::Convergence};
}

std::vector<PlotKind> availablePlotKinds(const PlanSeries& s) {
  std::vector<PlotKind> out;
  const bool trajectory = s.sampleCount() > 0;
  for (PlotKind k : allPlotKinds()) {
    bool ok = trajectory;
    if (k == PlotKind::Thrust) {
      ok = trajectory && s.thrusterCount > 0;
    } else if (k == PlotKind::Torque) {
      ok = trajectory && s.hasTorque();
    } else if (k == PlotKind::Convergence) {
      ok = !s.iterations.empty();
    }
    if (ok) {
      out.push_back(k);
    }
  }
  return out;
}

QString plotTitle(PlotKind kind) {
  switch (kind) {
    case PlotKind::Path:
      return QStringLiteral("Path");
    case PlotKind::Thrust:
      return QStringLiteral("Thrust per thruster");
    case PlotKind::Torque:
      return QStringLiteral("Torque");
    case PlotKind::Velocity:
      return QStringLiteral("Velocity");
    case PlotKind::AngularVelocity:
      return QStringLiteral("Angular velocity");
    case PlotKind::Convergence:
      return QStringLiteral("Convergence");
  }
  return {};
}

QString plotFileName(PlotKind kind) {
  switch (kind) {
    case PlotKind::Path:
      return QStringLiteral("path.png");
    case PlotKind::Thrust:
      return QStringLiteral("thrust.png");
    case PlotKind::Torque:
      return QStringLiteral("torque.png");
    case PlotKind::Velocity:
      return QStringLiteral("velocity.png");
    case PlotKind::AngularVelocity:
      return QStringLiteral("angular_velocity.png");
    case PlotKind::Convergence:
      return QStringLiteral("convergence.png");
  }
  return {};
}

std::array<std::array<int, 2>, 2> pathProjections(const PlanSeries& s) {
  Eigen::Vector3d along = Eigen::Vector3d::Zero();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  if (s.position.cols() > 0) {
    along = (s.position.col(s.position.cols() - 1) - s.position.col(0)).cwiseAbs();
    extent = s.position.rowwise().maxCoeff() - s.position.rowwise().minCoeff();
  }
  int a = 0;
  (along.maxCoeff() > 0.0 ? along : extent).maxCoeff(&a);
  int b = (a + 1) % 3;
  int c = (a + 2) % 3;
  if (extent[c] > extent[b]) {
    std::swap(b, c);
  }
  // Keep the frame's axis order within each plane (x–y, x–z, y–z; z vertical).
  auto ordered = [](int h, int v) { return std::array<int, 2>{std::min(h, v), std::max(h, v)}; };
  return {ordered(a, b), ordered(a, c)};
}

QChart* makePathChart(const PlanSeries& s, const scene::Scenario* scenario, int horizontal,
                      int vertical) {
  const QString h = QString::fromLatin1(kAxisNames[horizontal]);
  const QString v = QString::fromLatin1(kAxisNames[vertical]);
  const int depthAxis = 3 - horizontal - vertical;
  QChart* chart = styledChart(withScenario(
      QStringLiteral("%1 (%2–%3 projection)").arg(plotTitle(PlotKind::Path), h, v), scenario));

  // The view: the path and its waypoints, with a margin.
  double x0 = std::numeric_limits<double>::infinity();
  double x1 = -x0;
  double y0 = x0;
  double y1 = -x0;
  auto include = [&](double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  for (Eigen::Index k = 0; k < s.position.cols(); ++k) {
    include(s.position(horizontal, k), s.position(vertical, k));
  }
  for (Eigen::Index k = 0; k < s.waypoints.cols(); ++k) {
    include(s.waypoints(horizontal, k), s.waypoints(vertical, k));
  }
  if (!(x0 <= x1 && y0 <= y1)) {
    x0 = y0 = -1.0;
    x1 = y1 = 1.0;
  }
  const double margin = std::max(0.1, 0.15 * std::max(x1 - x0, y1 - y0));
  const QRectF data(QPointF(x0 - margin, y0 - margin), QPointF(x1 + margin, y1 + margin));

  // Obstacles first, so the path is drawn over them. One legend entry for all projected
  // outlines, one per mesh section.
  if (scenario != nullptr) {
    const QColor grey(0x55, 0x55, 0x55);
    const double depth = scenario->goal.position[depthAxis];
    const double shown = std::abs(depth) < 5e-7 ? 0.0 : depth;  // no "-4.4e-16 m"
    bool projectionNamed = false;
    for (const scene::ObstacleSpec& o : scenario->obstacles) {
      const ObstacleOutline outline = obstacleOutline(o, horizontal, vertical, depth);
      QString name = QStringLiteral("obstacles (outlines of their projections)");
      bool named = outline.section || outline.sectionMissed || !projectionNamed;
      if (outline.sectionMissed) {
        name = QStringLiteral("%1 (outline of its projection: no section at %2 = %3 m)")
                   .arg(QString::fromStdString(o.name), QString::fromLatin1(kAxisNames[depthAxis]))
                   .arg(shown, 0, 'g', 4);
      }
      if (outline.section) {
        name = QStringLiteral("%1 (section at %2 = %3 m)")
                   .arg(QString::fromStdString(o.name), QString::fromLatin1(kAxisNames[depthAxis]))
                   .arg(shown, 0, 'g', 4);
        if (!outline.problem.empty()) {
          name = QString::fromStdString(o.name) + QStringLiteral(": not drawn (") +
                 QString::fromStdString(outline.problem) + QStringLiteral(")");
        } else if (outline.polylines.empty()) {
          name += QStringLiteral(": the plane misses it");
        }
        if (outline.polylines.empty()) {
          addLineSeries(chart, name, {}, {}, grey, 1.5);
        }
      }
      for (const Polyline2& line : outline.polylines) {
        std::vector<double> xs, ys;
        for (const Eigen::Vector2d& p : line) {
          xs.push_back(p.x());
          ys.push_back(p.y());
        }
        QLineSeries* ls = addLineSeries(chart, name, xs, ys, grey, 1.5);
        if (!named) {
          for (QLegendMarker* m : chart->legend()->markers(ls)) {
            m->setVisible(false);
          }
        }
        named = false;
        projectionNamed = projectionNamed || (!outline.section && !outline.sectionMissed);
      }
    }
  }

  std::vector<double> xs(static_cast<std::size_t>(s.position.cols()));
  std::vector<double> ys(xs.size());
  for (Eigen::Index k = 0; k < s.position.cols(); ++k) {
    xs[static_cast<std::size_t>(k)] = s.position(horizontal, k);
    ys[static_cast<std::size_t>(k)] = s.position(vertical, k);
  }
  addLineSeries(chart, QStringLiteral("path"), xs, ys, seriesColor(0), 2.5);
  std::vector<QPointF> wps;
  for (Eigen::Index k = 0; k < s.waypoints.cols(); ++k) {
    wps.emplace_back(s.waypoints(horizontal, k), s.waypoints(vertical, k));
  }
  addMarkers(chart, QStringLiteral("waypoints"), wps, seriesColor(1),
             QScatterSeries::MarkerShapeCircle, 10.0);
  if (s.position.cols() > 0) {
    const Eigen::Index last = s.position.cols() - 1;
    addMarkers(chart, QStringLiteral("start"),
               {QPointF(s.position(horizontal, 0), s.position(vertical, 0))}, seriesColor(2),
               QScatterSeries::MarkerShapeTriangle, 16.0);
    addMarkers(chart, QStringLiteral("goal"),
               {QPointF(s.position(horizontal, last), s.position(vertical, last))}, seriesColor(3),
               QScatterSeries::MarkerShapeStar, 18.0);
  }

  QCategoryAxis* ax = styledValueAxis(h + QStringLiteral(" [m]"));
  QCategoryAxis* ay = styledValueAxis(v + QStringLiteral(" [m]"));
  attachToAllSeries(chart, ax, Qt::AlignBottom);
  attachToAllSeries(chart, ay, Qt::AlignLeft);
  keepEqualAspect(chart, ax, ay, data);
  return chart;
}

std::vector<QChart*> makePathCharts(const PlanSeries& s, const scene::Scenario* scenario) {
  std::vector<QChart*> out;
  for (const std::array<int, 2>& p : pathProjections(s)) {
    out.push_back(makePathChart(s, scenario, p[0], p[1]));
  }
  return out;
}

QChart* makeChart(PlotKind kind, const PlanSeries& s, const scene::Scenario* scenario) {
  switch (kind) {
    case PlotKind::Path: {
      const std::array<int, 2> p = pathProjections(s)[0];
      return makePathChart(s, scenario, p[0], p[1]);
    }
    case PlotKind::Thrust:
      return thrustChart(s, scenario);
    case PlotKind::Torque:
      return torqueChart(s, scenario);
    case PlotKind::Velocity:
      return timeChart(withScenario(plotTitle(kind), scenario),
                       QStringLiteral("velocity [m/s] (frame axes)"), s,
                       componentsAndNorm(s.velocity, QStringLiteral("speed ‖v‖")));
    case PlotKind::AngularVelocity:
      return timeChart(withScenario(plotTitle(kind), scenario),
                       QStringLiteral("angular velocity [rad/s] (body axes)"), s,
                       componentsAndNorm(s.omega, QStringLiteral("‖ω‖")));
    case PlotKind::Convergence:
      return convergenceChart(s, scenario);
  }
  return nullptr;
}

}  // namespace cubeplan::widgets
