#include "widgets/editor/pose_fields.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QStackedWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace cubeplan::widgets {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

bool sameRotation(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff() <= 1e-9;
}

Eigen::Matrix3d fromAxisAngle(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(degrees * kDeg, axis.normalized()).toRotationMatrix();
}

}  // namespace

Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R) {
  // |cos(pitch)| from the first column: accurate near ±90° where asin(−R₂₀) is not.
  const double c = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), c);
  if (c < 1e-12) {
    // Gimbal lock: only yaw − roll (pitch +90°) or yaw + roll (−90°) is defined; put it
    // all in yaw.
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Eigen::Matrix3d fromRollPitchYaw(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

QDoubleSpinBox* makeSpinBox(double min, double max, int decimals, const QString& suffix,
                            QWidget* parent) {
  auto* box = new QDoubleSpinBox(parent);
  box->setDecimals(decimals);
  box->setRange(min, max);
  box->setSuffix(suffix);
  box->setKeyboardTracking(false);
  box->setAccelerated(true);
  box->setSingleStep(std::pow(10.0, -std::min(decimals, 2)));
  box->setMinimumWidth(56);
  return box;
}

QComboBox* makeComboBox(QWidget* parent) {
  auto* box = new QComboBox(parent);
  box->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
  box->setMinimumContentsLength(8);
  return box;
}

void showValue(QDoubleSpinBox* box, double value) {
  const double shown = box->value();
  const double half = 0.5 * std::pow(10.0, -box->decimals());
  const double clamped = std::clamp(value, box->minimum(), box->maximum());
  if (std::abs(shown - clamped) < half) {
    return;
  }
  const QSignalBlocker block(box);
  box->setValue(clamped);
}

Vector3Edit::Vector3Edit(const QString& name, double min, double max, int decimals,
                         const QString& suffix, QWidget* parent)
    : QWidget(parent) {
  setObjectName(name);
  auto* row = new QHBoxLayout(this);
  row->setContentsMargins(0, 0, 0, 0);
  row->setSpacing(4);
  const char* axes[] = {"X", "Y", "Z"};
  for (int k = 0; k < 3; ++k) {
    boxes_[k] = makeSpinBox(min, max, decimals, suffix, this);
    boxes_[k]->setObjectName(name + QLatin1String(axes[k]));
    boxes_[k]->setToolTip(QString::fromLatin1(axes[k]).toLower());
    row->addWidget(boxes_[k], 1);
    connect(boxes_[k], &QDoubleSpinBox::valueChanged, this,
            [this, k](double v) { emit componentEdited(k, v); });
    connect(boxes_[k], &QDoubleSpinBox::editingFinished, this, &Vector3Edit::editingFinished);
  }
}

void Vector3Edit::setValue(const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) {
    showValue(boxes_[k], v[k]);
  }
}

Eigen::Vector3d Vector3Edit::value() const {
  return {boxes_[0]->value(), boxes_[1]->value(), boxes_[2]->value()};
}

void Vector3Edit::setSingleStep(double step) {
  for (QDoubleSpinBox* b : boxes_) {
    b->setSingleStep(step);
  }
}

OrientationEdit::OrientationEdit(const QString& name, QWidget* parent) : QWidget(parent) {
  setObjectName(name);
  auto* column = new QVBoxLayout(this);
  column->setContentsMargins(0, 0, 0, 0);
  column->setSpacing(2);
  mode_ = makeComboBox(this);
  mode_->setObjectName(name + "Mode");
  mode_->addItem(tr("Roll, pitch, yaw (°)"));
  mode_->addItem(tr("Axis and angle (°)"));
  mode_->setToolTip(
      tr("Roll/pitch/yaw: R = Rz(yaw) Ry(pitch) Rx(roll), body to frame.\n"
         "Axis and angle: a rotation by the angle about the axis (frame)."));
  column->addWidget(mode_);
  pages_ = new QStackedWidget(this);
  column->addWidget(pages_);

  auto* rpyPage = new QWidget(pages_);
  auto* rpyRow = new QHBoxLayout(rpyPage);
  rpyRow->setContentsMargins(0, 0, 0, 0);
  rpyRow->setSpacing(4);
  const char* rpyNames[] = {"Roll", "Pitch", "Yaw"};
  for (int k = 0; k < 3; ++k) {
    const double limit = k == 1 ? 90.0 : 180.0;
    rpy_[k] = makeSpinBox(-limit, limit, 3, QStringLiteral("°"), rpyPage);
    rpy_[k]->setObjectName(name + QLatin1String(rpyNames[k]));
    rpy_[k]->setToolTip(tr(rpyNames[k]));
    rpy_[k]->setSingleStep(5.0);
    if (k != 1) {
      rpy_[k]->setWrapping(true);
    }
    rpyRow->addWidget(rpy_[k], 1);
    connect(rpy_[k], &QDoubleSpinBox::valueChanged, this, [this, k](double v) { rpyEdited(k, v); });
    connect(rpy_[k], &QDoubleSpinBox::editingFinished, this, &OrientationEdit::editingFinished);
  }
  pages_->addWidget(rpyPage);

  auto* aaPage = new QWidget(pages_);
  auto* aaRow = new QHBoxLayout(aaPage);
  aaRow->setContentsMargins(0, 0, 0, 0);
  aaRow->setSpacing(4);
  const char* axisNames[] = {"AxisX", "AxisY", "AxisZ"};
  for (int k = 0; k < 3; ++k) {
    axis_[k] = makeSpinBox(-1e3, 1e3, 4, QString(), aaPage);
    axis_[k]->setObjectName(name + QLatin1String(axisNames[k]));
    axis_[k]->setToolTip(tr("Rotation axis, %1 (normalised)").arg(QChar('x' + k)));
    axis_[k]->setSingleStep(0.1);
    aaRow->addWidget(axis_[k], 1);
    connect(axis_[k], &QDoubleSpinBox::valueChanged, this, [this, k](double v) {
      axisValue_[k] = v;
      axisAngleEdited();
    });
    connect(axis_[k], &QDoubleSpinBox::editingFinished, this, &OrientationEdit::editingFinished);
  }
  angle_ = makeSpinBox(-360.0, 360.0, 3, QStringLiteral("°"), aaPage);
  angle_->setObjectName(name + "Angle");
  angle_->setToolTip(tr("Rotation angle about the axis"));
  angle_->setSingleStep(5.0);
  aaRow->addWidget(angle_, 1);
  connect(angle_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    angleValue_ = v;
    axisAngleEdited();
  });
  connect(angle_, &QDoubleSpinBox::editingFinished, this, &OrientationEdit::editingFinished);
  pages_->addWidget(aaPage);

  connect(mode_, &QComboBox::currentIndexChanged, this, [this](int i) {
    pages_->setCurrentIndex(i);
    emit modeChanged(this->mode());
  });
  display();
}

void OrientationEdit::setMode(Mode mode) {
  mode_->setCurrentIndex(mode == Mode::RollPitchYaw ? 0 : 1);
}

OrientationEdit::Mode OrientationEdit::mode() const {
  return mode_->currentIndex() == 0 ? Mode::RollPitchYaw : Mode::AxisAngle;
}

Eigen::Matrix3d OrientationEdit::attitude() const {
  return R_;
}

void OrientationEdit::setAttitude(const Eigen::Matrix3d& R) {
  R_ = R;
  if (!sameRotation(fromRollPitchYaw(rpyValue_ * kDeg), R)) {
    rpyValue_ = rollPitchYaw(R) / kDeg;
  }
  if (axisValue_.norm() == 0.0 || !sameRotation(fromAxisAngle(axisValue_, angleValue_), R)) {
    const Eigen::AngleAxisd aa(R);
    if (aa.angle() < 1e-12) {
      axisValue_ = Eigen::Vector3d::UnitZ();
      angleValue_ = 0.0;
    } else {
      axisValue_ = aa.axis();
      angleValue_ = aa.angle() / kDeg;
    }
  }
  display();
}

void OrientationEdit::display() {
  for (int k = 0; k < 3; ++k) {
    showValue(rpy_[k], rpyValue_[k]);
    showValue(axis_[k], axisValue_[k]);
  }
  showValue(angle_, angleValue_);
}

void OrientationEdit::rpyEdited(int k, double degrees) {
  rpyValue_[k] = degrees;
  R_ = fromRollPitchYaw(rpyValue_ * kDeg);
  emit attitudeEdited(R_);
}

void OrientationEdit::axisAngleEdited() {
  if (axisValue_.norm() == 0.0) {
    return;  // no axis yet: wait for a non-zero component
  }
  R_ = fromAxisAngle(axisValue_, angleValue_);
  emit attitudeEdited(R_);
}

}  // namespace cubeplan::widgets
