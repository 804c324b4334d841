#pragma once

#include <QElapsedTimer>
#include <QWidget>

class QComboBox;
class QLabel;
class QSlider;
class QTimer;
class QToolButton;

namespace cubeplan::widgets {

/// Plays a plan back: a time slider over [0, T], play/pause, a speed selector
/// (0.1× … 100×, default 10×) and the current time. While playing, a timer advances the
/// time at about 30 frames per second by the real time elapsed × speed, and stops at T.
/// Child object names: "slider", "play", "speed", "time".
class PlaybackBar : public QWidget {
  Q_OBJECT

 public:
  explicit PlaybackBar(QWidget* parent = nullptr);

  /// The plan's duration T, s (≥ 0; 0 disables the bar). Pauses, keeps the time if it is
  /// still within [0, T], else moves it to 0.
  void setDuration(double duration);
  double duration() const { return duration_; }
  double time() const { return time_; }
  bool isPlaying() const;
  /// Playback speed, simulated seconds per real second.
  double speed() const;
  /// Selects the listed speed closest to `factor`.
  void setSpeed(double factor);

 public slots:
  /// Moves to `t` clamped into [0, T]; emits timeChanged when the time changes.
  void setTime(double t);
  /// Starts playing (from 0 when at the end). No effect when T = 0.
  void play();
  void pause();
  void togglePlay();

 signals:
  /// The playback time, s, always within [0, T].
  void timeChanged(double t);
  void playingChanged(bool playing);

 private:
  void tick();
  void updateControls();
  int sliderPosition(double t) const;

  QToolButton* play_ = nullptr;
  QSlider* slider_ = nullptr;
  QComboBox* speed_ = nullptr;
  QLabel* label_ = nullptr;
  QTimer* timer_ = nullptr;
  QElapsedTimer wall_;
  double duration_ = 0.0;
  double time_ = 0.0;
  double sliderStep_ = 0.01;  // s per slider step
  bool settingSlider_ = false;
};

}  // namespace cubeplan::widgets
