#include "widgets/planning/playback_bar.hpp"

#include <QComboBox>
#include <QFontMetrics>
#include <QHBoxLayout>
#include <QLabel>
#include <QSlider>
#include <QStyle>
#include <QTimer>
#include <QToolButton>
#include <algorithm>
#include <cmath>

namespace cubeplan::widgets {

namespace {

constexpr double kSpeeds[] = {0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100};
constexpr int kDefaultSpeed = 6;  // 10×
constexpr int kFrameMs = 33;      // ~30 frames per second
constexpr int kSliderSteps = 100000;

QString timeText(double t, double total) {
  const int decimals = total < 100.0 ? 2 : 1;
  return QObject::tr("%1 / %2 s").arg(t, 0, 'f', decimals).arg(total, 0, 'f', decimals);
}

}  // namespace

PlaybackBar::PlaybackBar(QWidget* parent) : QWidget(parent) {
  play_ = new QToolButton;
  play_->setObjectName(QStringLiteral("play"));
  play_->setToolTip(tr("Play or pause the plan (Space when focused)"));
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName(QStringLiteral("slider"));
  slider_->setToolTip(tr("Playback time, s"));
  speed_ = new QComboBox;
  speed_->setObjectName(QStringLiteral("speed"));
  speed_->setToolTip(tr("Playback speed: simulated seconds per real second"));
  for (const double s : kSpeeds) {
    speed_->addItem(QStringLiteral("%1×").arg(s), s);
  }
  speed_->setCurrentIndex(kDefaultSpeed);
  label_ = new QLabel;
  label_->setObjectName(QStringLiteral("time"));
  label_->setToolTip(tr("Current time / plan duration"));
  label_->setMinimumWidth(QFontMetrics(label_->font()).horizontalAdvance(timeText(9999, 9999)));
  label_->setAlignment(Qt::AlignRight | Qt::AlignVCenter);

  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(4, 2, 4, 2);
  layout->addWidget(play_);
  layout->addWidget(slider_, 1);
  layout->addWidget(label_);
  layout->addWidget(speed_);

  timer_ = new QTimer(this);
  timer_->setInterval(kFrameMs);
  timer_->setTimerType(Qt::PreciseTimer);
  connect(timer_, &QTimer::timeout, this, &PlaybackBar::tick);
  connect(play_, &QToolButton::clicked, this, &PlaybackBar::togglePlay);
  connect(slider_, &QSlider::valueChanged, this, [this](int v) {
    if (!settingSlider_) {
      setTime(v == slider_->maximum() ? duration_ : v * sliderStep_);
    }
  });
  setDuration(0.0);
}

bool PlaybackBar::isPlaying() const {
  return timer_->isActive();
}

double PlaybackBar::speed() const {
  return speed_->currentData().toDouble();
}

void PlaybackBar::setSpeed(double factor) {
  int best = 0;
  for (int i = 0; i < speed_->count(); ++i) {
    if (std::abs(std::log(kSpeeds[i] / factor)) < std::abs(std::log(kSpeeds[best] / factor))) {
      best = i;
    }
  }
  speed_->setCurrentIndex(best);
}

void PlaybackBar::setDuration(double duration) {
  pause();
  duration_ = std::isfinite(duration) && duration > 0.0 ? duration : 0.0;
  sliderStep_ = duration_ > 0.0 ? duration_ / kSliderSteps : 1.0;
  settingSlider_ = true;
  slider_->setRange(0, duration_ > 0.0 ? kSliderSteps : 0);
  slider_->setSingleStep(std::max(1, kSliderSteps / 1000));
  slider_->setPageStep(kSliderSteps / 10);
  settingSlider_ = false;
  setEnabled(duration_ > 0.0);
  const double t = time_ <= duration_ ? time_ : 0.0;
  time_ = -1.0;  // force the update and the signal: T changed, so did what t means
  setTime(t);
}

void PlaybackBar::setTime(double t) {
  if (!std::isfinite(t)) {
    return;
  }
  t = std::clamp(t, 0.0, duration_);
  const bool changed = t != time_;
  time_ = t;
  settingSlider_ = true;
  slider_->setValue(sliderPosition(t));
  settingSlider_ = false;
  updateControls();
  if (changed) {
    emit timeChanged(time_);
  }
}

int PlaybackBar::sliderPosition(double t) const {
  if (duration_ <= 0.0) {
    return 0;
  }
  return std::clamp(static_cast<int>(std::lround(t / sliderStep_)), 0, kSliderSteps);
}

void PlaybackBar::play() {
  if (duration_ <= 0.0 || isPlaying()) {
    return;
  }
  if (time_ >= duration_) {
    setTime(0.0);
  }
  wall_.start();
  timer_->start();
  updateControls();
  emit playingChanged(true);
}

void PlaybackBar::pause() {
  if (!isPlaying()) {
    return;
  }
  timer_->stop();
  updateControls();
  emit playingChanged(false);
}

void PlaybackBar::togglePlay() {
  if (isPlaying()) {
    pause();
  } else {
    play();
  }
}

void PlaybackBar::tick() {
  const double dt = wall_.restart() / 1000.0;
  const double t = std::min(duration_, time_ + dt * speed());
  setTime(t);
  if (t >= duration_) {
    pause();
  }
}

void PlaybackBar::updateControls() {
  const bool playing = isPlaying();
  play_->setIcon(style()->standardIcon(playing ? QStyle::SP_MediaPause : QStyle::SP_MediaPlay));
  play_->setText(playing ? tr("Pause") : tr("Play"));
  label_->setText(timeText(time_, duration_));
}

}  // namespace cubeplan::widgets
