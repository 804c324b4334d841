#include "widgets/plots/study_chart.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "widgets/plots/chart_style.hpp"

namespace cubeplan::widgets {

QChart* makeCostStudyChart(const std::vector<CostCurve>& curves, StudyAxis axis,
                           const QString& title, const QString& costTitle) {
  QChart* chart = styledChart(title);
  double x0 = std::numeric_limits<double>::infinity();
  double x1 = -x0;
  double y0 = x0;
  double y1 = -x0;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const CostCurve& c = curves[i];
    const std::vector<double>& x = axis == StudyAxis::Iteration ? c.iteration : c.seconds;
    QLineSeries* s = addLineSeries(chart, QString::fromStdString(c.label), x, c.cost,
                                   seriesColor(static_cast<int>(i)), 2.5);
    s->setPointsVisible(x.size() <= 30);
    for (std::size_t k = 0; k < std::min(x.size(), c.cost.size()); ++k) {
      if (std::isfinite(x[k]) && std::isfinite(c.cost[k])) {
        x0 = std::min(x0, x[k]);
        x1 = std::max(x1, x[k]);
        y0 = std::min(y0, c.cost[k]);
        y1 = std::max(y1, c.cost[k]);
      }
    }
  }
  if (!(x0 <= x1)) {
    x0 = y0 = 0.0;
    x1 = y1 = 1.0;
  }
  QCategoryAxis* ax =
      styledValueAxis(axis == StudyAxis::Iteration ? QStringLiteral("iteration")
                                                   : QStringLiteral("mean wall time [s]"));
  setPaddedRange(ax, 0.0, x1, 0.02);
  QCategoryAxis* ay = styledValueAxis(costTitle);
  setPaddedRange(ay, y0, y1);
  attachToAllSeries(chart, ax, Qt::AlignBottom);
  attachToAllSeries(chart, ay, Qt::AlignLeft);
  return chart;
}

}  // namespace cubeplan::widgets
