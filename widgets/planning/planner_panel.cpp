#include "widgets/planning/planner_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QRegularExpression>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <QValidator>
#include <algorithm>
#include <cmath>
#include <functional>
#include <thread>

#include "widgets/planning/planner_runner.hpp"

namespace cubeplan::widgets {

namespace {

constexpr double kLongestHorizon = 1e6;  // s; far beyond any proximity manoeuvre
constexpr double kShortestTime = 1e-3;   // s; the editors' resolution

/// A spin box for small non-negative tolerances: shows 'g' notation (1e-05), accepts it
/// when typed, keeps the full double, and steps by decades.
class ScientificSpinBox : public QDoubleSpinBox {
 public:
  explicit ScientificSpinBox(QWidget* parent = nullptr) : QDoubleSpinBox(parent) {
    setDecimals(323);  // no rounding: the value is kept as given
  }

  QString textFromValue(double value) const override { return locale().toString(value, 'g', 6); }

  double valueFromText(const QString& text) const override {
    return locale().toDouble(text.trimmed());
  }

  QValidator::State validate(QString& text, int&) const override {
    const QString t = text.trimmed();
    if (t.isEmpty()) {
      return QValidator::Intermediate;
    }
    bool ok = false;
    const double v = locale().toDouble(t, &ok);
    if (ok) {
      return v >= minimum() && v <= maximum() ? QValidator::Acceptable : QValidator::Intermediate;
    }
    const QString dot = QRegularExpression::escape(locale().decimalPoint());
    static const QString pattern = QStringLiteral("^[0-9]*(%1[0-9]*)?([eE][-+]?[0-9]*)?$");
    return QRegularExpression(pattern.arg(dot)).match(t).hasMatch() ? QValidator::Intermediate
                                                                    : QValidator::Invalid;
  }

  void stepBy(int steps) override {
    const double v = value();
    if (v <= 0.0) {
      if (steps > 0) {
        setValue(1e-6 * std::pow(10.0, steps - 1));
      }
      return;
    }
    const double next = v * std::pow(10.0, steps);
    setValue(next < 1e-12 ? minimum() : next);
  }

 protected:
  StepEnabled stepEnabled() const override {
    StepEnabled e = StepNone;
    if (value() > minimum()) {
      e |= StepDownEnabled;
    }
    if (value() < maximum()) {
      e |= StepUpEnabled;
    }
    return e;
  }
};

/// Accepts the decimal integers 0 … 2⁶⁴ − 1; an unfinished edit reverts to `fallback`.
class SeedValidator : public QValidator {
 public:
  SeedValidator(QObject* parent, std::function<std::uint64_t()> fallback)
      : QValidator(parent), fallback_(std::move(fallback)) {}

  State validate(QString& input, int&) const override {
    if (input.isEmpty()) {
      return Intermediate;
    }
    for (const QChar c : input) {
      if (c < QLatin1Char('0') || c > QLatin1Char('9')) {
        return Invalid;
      }
    }
    bool ok = false;
    input.toULongLong(&ok);
    return ok ? Acceptable : Invalid;
  }

  void fixup(QString& input) const override { input = QString::number(fallback_()); }

 private:
  std::function<std::uint64_t()> fallback_;
};

QSpinBox* intEditor(const char* name, int lo, int hi, const QString& tip) {
  auto* s = new QSpinBox;
  s->setObjectName(QString::fromLatin1(name));
  s->setRange(lo, hi);
  s->setKeyboardTracking(false);
  s->setToolTip(tip);
  return s;
}

QDoubleSpinBox* realEditor(QDoubleSpinBox* s, const char* name, double lo, double hi, int decimals,
                           double step, const QString& suffix, const QString& tip) {
  s->setObjectName(QString::fromLatin1(name));
  if (decimals >= 0) {
    s->setDecimals(decimals);
  }
  s->setRange(lo, hi);
  s->setSingleStep(step);
  s->setSuffix(suffix);
  s->setKeyboardTracking(false);
  s->setToolTip(tip);
  return s;
}

int eliteSize(int samples, double fraction) {
  const int n = static_cast<int>(std::ceil(fraction * samples - 1e-9));
  return std::clamp(n, 1, std::max(1, samples));
}

QString iterationsText(int n) {
  return n == 1 ? PlannerPanel::tr("1 iteration") : PlannerPanel::tr("%1 iterations").arg(n);
}

QString costText(double cost) {
  return std::isfinite(cost) ? QString::number(cost, 'g', 6) : QStringLiteral("none feasible yet");
}

}  // namespace

bool operator==(const PlannerSettings& a, const PlannerSettings& b) {
  const scene::PlannerSpec& p = a.planner;
  const scene::PlannerSpec& q = b.planner;
  const scene::HorizonSpec& h = a.horizon;
  const scene::HorizonSpec& g = b.horizon;
  return p.waypoints == q.waypoints && p.samples == q.samples &&
         p.eliteFraction == q.eliteFraction && p.iterations == q.iterations &&
         p.klTolerance == q.klTolerance && p.smoothing == q.smoothing &&
         p.components == q.components && p.maxComponents == q.maxComponents && p.seed == q.seed &&
         p.threads == q.threads && p.controlStep == q.controlStep && h.free == g.free &&
         h.duration == g.duration && (!h.free || (h.min == g.min && h.max == g.max));
}

PlannerPanel::PlannerPanel(QWidget* parent) : QWidget(parent) {
  registerPlanningMetaTypes();
  qRegisterMetaType<PlannerSettings>("cubeplan::widgets::PlannerSettings");

  // --- Cross-entropy settings ---
  samples_ = intEditor("samples", 2, 1000000,
                       tr("N: samples drawn per iteration (≥ 2). More samples explore better "
                          "and take proportionally longer."));
  eliteFraction_ = realEditor(new QDoubleSpinBox, "eliteFraction", 1e-4, 1.0, 4, 0.01, QString(),
                              tr("ρ: fraction of the samples kept as the elite set, in (0, 1]; "
                                 "the elite has ⌈ρN⌉ samples."));
  iterations_ =
      intEditor("iterations", 1, 100000, tr("Maximum number of cross-entropy iterations (≥ 1)."));
  klTolerance_ = realEditor(new ScientificSpinBox, "klTolerance", 0.0, 10.0, -1, 1.0, QString(),
                            tr("ε: stop when the KL divergence between successive sampling "
                               "distributions falls below ε (nats, ≥ 0; 0 runs every "
                               "iteration). The arrows step by a factor of 10."));
  smoothing_ = realEditor(new QDoubleSpinBox, "smoothing", 1e-3, 1.0, 3, 0.05, QString(),
                          tr("α: weight of the new estimate when smoothing the sampling "
                             "distribution after an iteration with a feasible elite, in "
                             "(0, 1]; 1 = no smoothing. After an infeasible iteration the "
                             "new estimate is taken whole."));
  adaptive_ = new QCheckBox(tr("adaptive"));
  adaptive_->setObjectName(QStringLiteral("adaptive"));
  adaptive_->setToolTip(
      tr("Choose the number of mixture components per iteration "
         "(Figueiredo–Jain), up to K max."));
  components_ = intEditor("components", 1, 1,
                          tr("K: Gaussian mixture components of the sampling distribution, "
                             "1 … ⌈ρN⌉."));
  maxComponents_ = intEditor("maxComponents", 1, 64,
                             tr("K max: the most components the adaptive choice may use."));
  seed_ = new QLineEdit;
  seed_->setObjectName(QStringLiteral("seed"));
  seed_->setValidator(new SeedValidator(seed_, [this] { return seedValue_; }));
  seed_->setToolTip(
      tr("Seed of the random number generator, 0 … 2⁶⁴ − 1. The same seed and "
         "settings give the same plan on any number of threads."));
  threads_ = intEditor("threads", 0, 1024,
                       tr("Worker threads evaluating samples, 0 = all cores. Does not change "
                          "the result, only the time."));
  threads_->setSpecialValueText(
      tr("all cores (%1)").arg(std::max(1u, std::thread::hardware_concurrency())));

  auto* componentsRow = new QHBoxLayout;
  componentsRow->setContentsMargins(0, 0, 0, 0);
  componentsRow->addWidget(components_, 1);
  componentsRow->addWidget(adaptive_);

  auto* optimizerBox = new QGroupBox(tr("Cross-entropy optimizer"));
  auto* of = new QFormLayout(optimizerBox);
  of->addRow(tr("Samples N"), samples_);
  of->addRow(tr("Elite fraction ρ"), eliteFraction_);
  of->addRow(tr("Iterations (max)"), iterations_);
  of->addRow(tr("KL tolerance ε"), klTolerance_);
  of->addRow(tr("Smoothing α"), smoothing_);
  of->addRow(tr("Components K"), componentsRow);
  of->addRow(tr("K max (adaptive)"), maxComponents_);
  of->addRow(tr("Seed"), seed_);
  of->addRow(tr("Threads"), threads_);

  // --- Trajectory ---
  waypoints_ = intEditor("waypoints", 0, 256,
                         tr("m: intermediate waypoints between start and goal (0 … 256); each "
                            "has a position and an attitude the optimizer chooses."));
  controlStep_ = realEditor(new QDoubleSpinBox, "controlStep", kShortestTime, kLongestHorizon, 3,
                            0.1, tr(" s"),
                            tr("h: control step, s. The plan's controls are sampled (and held) "
                               "every h; at most the horizon."));
  horizonMode_ = new QComboBox;
  horizonMode_->setObjectName(QStringLiteral("horizonMode"));
  horizonMode_->addItem(tr("fixed"));
  horizonMode_->addItem(tr("free (planner picks T)"));
  horizonMode_->setToolTip(
      tr("Fixed: the manoeuvre takes exactly T. Free: the planner chooses "
         "T between min and max, starting from T."));
  duration_ = realEditor(new QDoubleSpinBox, "duration", kShortestTime, kLongestHorizon, 3, 10.0,
                         tr(" s"), tr("T: duration of the manoeuvre, s (> 0)."));
  horizonMin_ = realEditor(new QDoubleSpinBox, "horizonMin", 0.0, kLongestHorizon, 3, 10.0,
                           tr(" s"), tr("Shortest horizon the planner may choose, s (≥ 0)."));
  horizonMax_ = realEditor(new QDoubleSpinBox, "horizonMax", kShortestTime, kLongestHorizon, 3,
                           10.0, tr(" s"), tr("Longest horizon the planner may choose, s (> 0)."));
  durationLabel_ = new QLabel(tr("Horizon T"));

  auto* trajectoryBox = new QGroupBox(tr("Trajectory"));
  auto* tf = new QFormLayout(trajectoryBox);
  tf->addRow(tr("Waypoints m"), waypoints_);
  tf->addRow(tr("Control step h"), controlStep_);
  tf->addRow(tr("Horizon"), horizonMode_);
  tf->addRow(durationLabel_, duration_);
  tf->addRow(tr("T min"), horizonMin_);
  tf->addRow(tr("T max"), horizonMax_);

  // --- Run ---
  plan_ = new QPushButton(tr("Plan"));
  plan_->setObjectName(QStringLiteral("plan"));
  plan_->setToolTip(tr("Plan the scenario with these settings (on a worker thread)."));
  stop_ = new QPushButton(tr("Stop"));
  stop_->setObjectName(QStringLiteral("stop"));
  stop_->setToolTip(tr("Stop planning and keep the best plan found so far."));
  progress_ = new QProgressBar;
  progress_->setObjectName(QStringLiteral("progress"));
  progress_->setRange(0, 1);
  progress_->setValue(0);
  progress_->setFormat(tr("not run yet"));
  progress_->setToolTip(
      tr("Iterations completed / the iteration limit (a run may converge "
         "earlier)."));
  bestCost_ = new QLabel(QStringLiteral("–"));
  bestCost_->setObjectName(QStringLiteral("bestCost"));
  bestCost_->setToolTip(
      tr("Cost of the best feasible sample so far (the scenario's cost "
         "model; thrust–torque: N·s)."));
  feasibleFraction_ = new QLabel(QStringLiteral("–"));
  feasibleFraction_->setObjectName(QStringLiteral("feasibleFraction"));
  feasibleFraction_->setToolTip(
      tr("Share of the last iteration's samples that met every "
         "constraint."));
  elapsed_ = new QLabel(QStringLiteral("–"));
  elapsed_->setObjectName(QStringLiteral("elapsed"));
  elapsed_->setToolTip(tr("Wall time since Plan was pressed."));
  status_ = new QLabel;
  status_->setObjectName(QStringLiteral("status"));
  status_->setWordWrap(true);
  status_->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* buttons = new QHBoxLayout;
  buttons->addWidget(plan_);
  buttons->addWidget(stop_);
  auto* runBox = new QGroupBox(tr("Run"));
  auto* rl = new QVBoxLayout(runBox);
  rl->addLayout(buttons);
  rl->addWidget(progress_);
  auto* grid = new QGridLayout;
  grid->addWidget(new QLabel(tr("Best cost")), 0, 0);
  grid->addWidget(bestCost_, 0, 1);
  grid->addWidget(new QLabel(tr("Feasible")), 1, 0);
  grid->addWidget(feasibleFraction_, 1, 1);
  grid->addWidget(new QLabel(tr("Elapsed")), 2, 0);
  grid->addWidget(elapsed_, 2, 1);
  grid->setColumnStretch(1, 1);
  rl->addLayout(grid);
  rl->addWidget(status_);

  auto* layout = new QVBoxLayout(this);
  layout->addWidget(optimizerBox);
  layout->addWidget(trajectoryBox);
  layout->addWidget(runBox);
  layout->addStretch(1);

  clock_ = new QTimer(this);
  clock_->setInterval(100);
  connect(clock_, &QTimer::timeout, this, &PlannerPanel::updateElapsed);

  setSettings(PlannerSettings{});

  const auto edited = [this] { onEdited(); };
  for (QSpinBox* s : {samples_, waypoints_, components_, maxComponents_, iterations_, threads_}) {
    connect(s, &QSpinBox::valueChanged, this, edited);
  }
  for (QDoubleSpinBox* s : {eliteFraction_, klTolerance_, smoothing_, controlStep_, duration_,
                            horizonMin_, horizonMax_}) {
    connect(s, &QDoubleSpinBox::valueChanged, this, edited);
  }
  connect(adaptive_, &QCheckBox::toggled, this, edited);
  connect(horizonMode_, &QComboBox::currentIndexChanged, this, [this](int index) {
    if (updating_) {
      return;
    }
    if (index == 1) {  // free: start with a range around the current T
      const QSignalBlocker b1(horizonMin_), b2(horizonMax_);
      horizonMax_->setMinimum(kShortestTime);
      horizonMax_->setValue(std::max(horizonMax_->value(), duration_->value()));
      horizonMin_->setMaximum(kLongestHorizon);
      horizonMin_->setValue(std::min(horizonMin_->value(), duration_->value()));
    }
    onEdited();
  });
  connect(seed_, &QLineEdit::editingFinished, this, [this] {
    bool ok = false;
    const std::uint64_t v = seed_->text().toULongLong(&ok);
    if (!ok) {
      seed_->setText(QString::number(seedValue_));
      return;
    }
    seed_->setText(QString::number(v));  // normalised (no leading zeros)
    if (v != seedValue_) {
      seedValue_ = v;
      onEdited();
    }
  });
  connect(plan_, &QPushButton::clicked, this, &PlannerPanel::planRequested);
  connect(stop_, &QPushButton::clicked, this, [this] {
    stopPressed_ = true;
    stop_->setEnabled(false);
    status_->setText(tr("Stopping…"));
    emit stopRequested();
  });
  setRunning(false);
}

PlannerPanel::~PlannerPanel() = default;

void PlannerPanel::setSettings(const PlannerSettings& s) {
  updating_ = true;
  {
    // Wide ranges first, so that values are not clamped by the previous ones' bounds.
    components_->setMaximum(1024);
    controlStep_->setMaximum(kLongestHorizon);
    duration_->setRange(kShortestTime, kLongestHorizon);
    horizonMin_->setMaximum(kLongestHorizon);
    horizonMax_->setMinimum(kShortestTime);

    const scene::PlannerSpec& p = s.planner;
    samples_->setValue(p.samples);
    eliteFraction_->setValue(p.eliteFraction);
    waypoints_->setValue(p.waypoints);
    adaptive_->setChecked(p.components == 0);
    if (p.components > 0) {
      components_->setValue(p.components);
    }
    maxComponents_->setValue(p.maxComponents);
    iterations_->setValue(p.iterations);
    klTolerance_->setValue(p.klTolerance);
    smoothing_->setValue(p.smoothing);
    seedValue_ = p.seed;
    seed_->setText(QString::number(p.seed));
    threads_->setValue(p.threads);
    controlStep_->setValue(p.controlStep);

    const scene::HorizonSpec& h = s.horizon;
    horizonMode_->setCurrentIndex(h.free ? 1 : 0);
    duration_->setValue(h.duration);
    horizonMin_->setValue(h.free ? h.min : 0.0);
    horizonMax_->setValue(h.free ? h.max : std::max(h.max, h.duration));
    applyConstraints();
  }
  updating_ = false;
}

PlannerSettings PlannerPanel::settings() const {
  PlannerSettings s;
  scene::PlannerSpec& p = s.planner;
  p.samples = samples_->value();
  p.eliteFraction = eliteFraction_->value();
  p.waypoints = waypoints_->value();
  p.components = adaptive_->isChecked() ? 0 : components_->value();
  p.maxComponents = maxComponents_->value();
  p.iterations = iterations_->value();
  p.klTolerance = klTolerance_->value();
  p.smoothing = smoothing_->value();
  p.seed = seedValue_;
  p.threads = threads_->value();
  p.controlStep = controlStep_->value();
  scene::HorizonSpec& h = s.horizon;
  h.free = horizonMode_->currentIndex() == 1;
  h.duration = duration_->value();
  h.min = h.free ? horizonMin_->value() : 0.0;
  h.max = h.free ? horizonMax_->value() : 0.0;
  return s;
}

void PlannerPanel::onEdited() {
  if (updating_) {
    return;  // a range change of applyConstraints() or setSettings(): not the user's edit
  }
  updating_ = true;
  applyConstraints();
  updating_ = false;
  emit settingsEdited(settings());
}

void PlannerPanel::applyConstraints() {
  // K ≤ ⌈ρN⌉; K is ignored when adaptive, K max only used then.
  components_->setMaximum(eliteSize(samples_->value(), eliteFraction_->value()));
  components_->setEnabled(!adaptive_->isChecked());
  maxComponents_->setEnabled(adaptive_->isChecked());

  const bool free = horizonMode_->currentIndex() == 1;
  horizonMin_->setEnabled(free);
  horizonMax_->setEnabled(free);
  durationLabel_->setText(free ? tr("Initial T") : tr("Horizon T"));
  duration_->setToolTip(free ? tr("Initial guess of the horizon, s, within [T min, T max].")
                             : tr("T: duration of the manoeuvre, s (> 0)."));
  if (free) {
    // min ≤ T ≤ max: the edited field wins, the others' ranges follow it.
    horizonMin_->setMaximum(horizonMax_->value());
    horizonMax_->setMinimum(std::max(kShortestTime, horizonMin_->value()));
    duration_->setRange(std::max(kShortestTime, horizonMin_->value()), horizonMax_->value());
  } else {
    horizonMin_->setMaximum(kLongestHorizon);
    horizonMax_->setMinimum(kShortestTime);
    duration_->setRange(kShortestTime, kLongestHorizon);
  }
  // h ≤ T (≤ T min for a free horizon with T min > 0).
  const double shortest =
      free && horizonMin_->value() > 0.0 ? horizonMin_->value() : duration_->value();
  controlStep_->setMaximum(std::max(kShortestTime, shortest));
}

void PlannerPanel::connectRunner(PlannerRunner* runner) {
  connect(runner, &PlannerRunner::started, this, [this, runner] {
    const auto snapshot = runner->snapshot();
    runStarted(snapshot ? snapshot->planner.iterations : iterations_->value());
  });
  connect(runner, &PlannerRunner::progress, this, &PlannerPanel::runProgress);
  connect(runner, &PlannerRunner::finished, this, &PlannerPanel::runFinished);
  connect(runner, &PlannerRunner::failed, this, &PlannerPanel::runFailed);
  connect(this, &PlannerPanel::stopRequested, runner, &PlannerRunner::stop);
}

void PlannerPanel::setRunning(bool running) {
  running_ = running;
  plan_->setEnabled(!running);
  stop_->setEnabled(running);
  if (running) {
    clock_->start();
  } else {
    clock_->stop();
  }
}

void PlannerPanel::updateElapsed() {
  if (runTime_.isValid()) {
    elapsed_->setText(tr("%1 s").arg(runTime_.elapsed() / 1000.0, 0, 'f', 1));
  }
}

void PlannerPanel::runStarted(int maxIterations) {
  stopPressed_ = false;
  progress_->setRange(0, std::max(1, maxIterations));
  progress_->setValue(0);
  progress_->setFormat(tr("%v / %m iterations"));
  bestCost_->setText(QStringLiteral("–"));
  feasibleFraction_->setText(QStringLiteral("–"));
  status_->setStyleSheet(QString());
  status_->setText(tr("Planning…"));
  runTime_.start();
  updateElapsed();
  setRunning(true);
}

void PlannerPanel::runProgress(const planner::CrossEntropyStatistics& s) {
  progress_->setValue(std::min(progress_->maximum(), s.iteration + 1));
  bestCost_->setText(costText(s.bestCost));
  feasibleFraction_->setText(tr("%1 %").arg(100.0 * s.feasibleFraction, 0, 'f', 1));
  if (!stopPressed_) {
    status_->setText(s.infeasible ? tr("Planning… iteration %1: too few feasible samples, "
                                       "moving toward feasibility")
                                        .arg(s.iteration + 1)
                                  : tr("Planning… iteration %1").arg(s.iteration + 1));
  }
}

void PlannerPanel::runFinished(std::shared_ptr<const PlanResult> result) {
  setRunning(false);
  if (!result) {
    return;
  }
  const planner::Plan& p = result->plan;
  const int n = static_cast<int>(p.iterations.size());
  elapsed_->setText(tr("%1 s").arg(result->elapsedSeconds, 0, 'f', 1));
  if (!p.iterations.empty()) {
    progress_->setValue(std::min(progress_->maximum(), n));
    feasibleFraction_->setText(
        tr("%1 %").arg(100.0 * p.iterations.back().feasibleFraction, 0, 'f', 1));
  }
  if (p.status == planner::PlanStatus::Planned) {
    bestCost_->setText(costText(p.cost));
  }
  const bool hasPlan = !p.trajectory.points.empty();
  const bool feasible = hasPlan && p.violation <= 0.0;
  QString text;
  status_->setStyleSheet(QString());
  switch (p.status) {
    case planner::PlanStatus::Planned:
      text = p.optimizerStatus == planner::CrossEntropyStatus::Converged
                 ? tr("Planned: converged after %1.").arg(iterationsText(n))
                 : tr("Planned: %1, the iteration limit.").arg(iterationsText(n));
      break;
    case planner::PlanStatus::Cancelled:
      if (!hasPlan) {
        text = tr("Stopped before any sample was evaluated: no plan.");
      } else if (feasible) {
        bestCost_->setText(costText(p.cost));
        text = tr("Stopped after %1: showing the best plan so far.").arg(iterationsText(n));
      } else {
        text = tr("Stopped after %1: no sample met every constraint yet; showing the "
                  "least-violating one.")
                   .arg(iterationsText(n));
      }
      break;
    case planner::PlanStatus::NoFeasiblePlan:
      status_->setStyleSheet(QStringLiteral("color: #b00020;"));
      text = tr("No feasible plan after %1: no sample met every constraint. Try more "
                "samples or iterations, a longer horizon, more waypoints, or looser "
                "constraints.")
                 .arg(iterationsText(n));
      break;
  }
  for (const std::string& w : result->warnings) {
    text += QStringLiteral("\n") + tr("Warning: %1").arg(QString::fromStdString(w));
  }
  status_->setText(text);
}

void PlannerPanel::runFailed(const QString& message) {
  setRunning(false);
  status_->setStyleSheet(QStringLiteral("color: #b00020;"));
  status_->setText(tr("Cannot plan: %1").arg(message));
  auto* box = new QMessageBox(QMessageBox::Warning, tr("Cannot plan this scenario"),
                              tr("The scenario cannot be planned:\n\n%1\n\nChange the named "
                                 "field and press Plan again; the scene is unchanged.")
                                  .arg(message),
                              QMessageBox::Ok, this);
  box->setObjectName(QStringLiteral("planningError"));
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
}

}  // namespace cubeplan::widgets
