#include "widgets/testbed/camera_view_dock.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPushButton>
#include <QSpinBox>
#include <QSplitter>
#include <QTextBrowser>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace cubeplan::widgets {

namespace tb = cubeplan::testbed;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kEllipseScale = 20.0;

QImage toQImage(const tb::Image& image) {
  if (image.empty())
    return {};
  const QImage::Format format =
      image.channels == 3 ? QImage::Format_BGR888 : QImage::Format_Grayscale8;
  return QImage(image.pixels.data(), image.width, image.height, image.width * image.channels,
                format)
      .copy();
}

QRectF fit(QSizeF size, const QRectF& area) {
  if (size.isEmpty())
    return area;
  const double s = std::min(area.width() / size.width(), area.height() / size.height());
  const QSizeF scaled = size * s;
  return QRectF(area.center() - QPointF(scaled.width() / 2, scaled.height() / 2), scaled);
}

Eigen::Matrix3d fromRollPitchYaw(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

QString n(double v, int digits) {
  return QString::number(v, 'f', digits);
}

}  // namespace

// --- LedImageView ---

LedImageView::LedImageView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(240, 180);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void LedImageView::setFrame(std::shared_ptr<const tb::CameraViewSnapshot> snapshot) {
  if (!snapshot || !snapshot->image)
    image_ = QImage();
  else if (!snapshot_ || snapshot_->image != snapshot->image)
    image_ = toQImage(*snapshot->image);
  snapshot_ = std::move(snapshot);
  update();
}

void LedImageView::setEllipses(bool shown) {
  ellipses_ = shown;
  update();
}

void LedImageView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(20, 20, 20));
  if (image_.isNull() || !snapshot_) {
    p.setPen(QColor(200, 200, 200));
    p.drawText(rect(), Qt::AlignCenter, tr("Open an image, a folder, a camera or the renderer"));
    return;
  }
  p.setRenderHint(QPainter::Antialiasing);
  const QRectF target = fit(image_.size(), rect());
  p.drawImage(target, image_);
  const double s = target.width() / image_.width();
  auto map = [&](const Eigen::Vector2d& q) {
    return target.topLeft() + QPointF(q.x() + 0.5, q.y() + 0.5) * s;
  };
  const auto& spots = snapshot_->detection.spots;
  p.setPen(QPen(QColor(0, 230, 255), 1.2));
  for (const tb::LedSpot& spot : spots) {
    const QPointF c = map(spot.pixel);
    p.drawLine(c - QPointF(5, 0), c + QPointF(5, 0));
    p.drawLine(c - QPointF(0, 5), c + QPointF(0, 5));
  }
  const QColor magenta(255, 60, 230);
  for (const tb::CameraViewVehicle& v : snapshot_->vehicles) {
    if (!v.estimate.found())
      continue;
    for (std::size_t i = 0; i < v.reprojected.size(); ++i) {
      const Eigen::Vector2d& u = v.reprojected[i];
      if (!u.allFinite())
        continue;
      const QPointF c = map(u);
      p.setPen(QPen(magenta, 1.6));
      p.drawEllipse(c, 6.0, 6.0);
      if (i < v.spotOfLed.size() && v.spotOfLed[i] >= 0 &&
          v.spotOfLed[i] < static_cast<int>(spots.size()))
        p.drawLine(c, map(spots[static_cast<std::size_t>(v.spotOfLed[i])].pixel));
      if (ellipses_ && i < v.ellipses.size()) {
        const auto& e = v.ellipses[i];
        p.save();
        p.translate(c);
        p.rotate(e.angle / kDeg);
        p.setPen(QPen(QColor(255, 220, 60), 1.0));
        p.drawEllipse(QPointF(0, 0), kEllipseScale * e.a * s, kEllipseScale * e.b * s);
        p.restore();
      }
    }
    if (!v.reprojected.empty() && v.reprojected.front().allFinite()) {
      p.setPen(magenta);
      p.drawText(map(v.reprojected.front()) + QPointF(10, -10),
                 QString::fromStdString(v.estimate.vehicle));
    }
  }
  p.setPen(QColor(230, 230, 230));
  p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignLeft | Qt::AlignTop,
             tr("%1 — %2 spots; + centroid, ○ pattern reprojected%3")
                 .arg(QString::fromStdString(snapshot_->frameLabel))
                 .arg(spots.size())
                 .arg(ellipses_ ? tr(", ellipse 1σ × %1").arg(kEllipseScale) : QString()));
}

// --- CameraViewDock ---

CameraViewDock::CameraViewDock(QWidget* parent) : QDockWidget(tr("Camera View"), parent) {
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);

  // Files.
  auto* files = new QGridLayout;
  auto* cameraButton = new QPushButton(tr("Camera File…"));
  cameraButton->setObjectName("cameraViewCameraFile");
  auto* patternsButton = new QPushButton(tr("LED Patterns…"));
  patternsButton->setObjectName("cameraViewPatterns");
  cameraLabel_ = new QLabel;
  cameraLabel_->setObjectName("cameraViewCameraLabel");
  patternsLabel_ = new QLabel;
  files->addWidget(cameraButton, 0, 0);
  files->addWidget(cameraLabel_, 0, 1);
  files->addWidget(patternsButton, 1, 0);
  files->addWidget(patternsLabel_, 1, 1);
  files->setColumnStretch(1, 1);
  layout->addLayout(files);

  // Sources.
  auto* sources = new QHBoxLayout;
  auto* imageButton = new QPushButton(tr("Image…"));
  auto* folderButton = new QPushButton(tr("Folder…"));
  back_ = new QPushButton(tr("◀"));
  back_->setToolTip(tr("Previous image of the folder"));
  forward_ = new QPushButton(tr("▶"));
  forward_->setToolTip(tr("Next image of the folder (or the renderer's next frame)"));
  play_ = new QPushButton(tr("Play"));
  play_->setObjectName("cameraViewPlay");
  play_->setCheckable(true);
  liveSource_ = new QLineEdit("0");
  liveSource_->setToolTip(tr("A camera's device index (0, 1, ...) or a video file or stream"));
  liveSource_->setMaximumWidth(120);
  auto* liveButton = new QPushButton(tr("Open Camera"));
  auto* rendererButton = new QPushButton(tr("Renderer"));
  rendererButton->setObjectName("cameraViewRenderer");
  rendererButton->setToolTip(
      tr("Synthetic frames: the first vehicle moving on a path chosen by the seed"));
  seed_ = new QSpinBox;
  seed_->setRange(1, 1000000);
  seed_->setValue(1);
  seed_->setPrefix(tr("seed "));
  for (QWidget* w :
       std::initializer_list<QWidget*>{imageButton, folderButton, back_, forward_, play_})
    sources->addWidget(w);
  sources->addStretch(1);
  layout->addLayout(sources);
  auto* sources2 = new QHBoxLayout;
  for (QWidget* w : std::initializer_list<QWidget*>{liveSource_, liveButton, rendererButton, seed_})
    sources2->addWidget(w);
  sources2->addStretch(1);
  layout->addLayout(sources2);

  auto* split = new QSplitter(Qt::Vertical);
  image_ = new LedImageView;
  split->addWidget(image_);
  auto* lower = new QWidget;
  auto* lowerLayout = new QVBoxLayout(lower);
  lowerLayout->setContentsMargins(0, 0, 0, 0);
  poses_ = new QTextBrowser;
  poses_->setObjectName("cameraViewPoses");
  lowerLayout->addWidget(poses_, 2);

  // Camera placement in the scene.
  auto* place = new QGroupBox(tr("Camera in the scene"));
  place->setToolTip(
      tr("The camera's pose in the scene frame: position and roll/pitch/yaw (z-y-x) of its "
         "axes (x right, y down, z forward); the default looks down at the origin from 1 m"));
  auto* placeLayout = new QGridLayout(place);
  const char* names[6] = {"x (m)", "y (m)", "z (m)", "roll (°)", "pitch (°)", "yaw (°)"};
  for (int k = 0; k < 6; ++k) {
    placement_[k] = new QDoubleSpinBox;
    placement_[k]->setRange(k < 3 ? -100.0 : -180.0, k < 3 ? 100.0 : 180.0);
    placement_[k]->setDecimals(k < 3 ? 3 : 1);
    placement_[k]->setSingleStep(k < 3 ? 0.05 : 5.0);
    placement_[k]->setObjectName(QStringLiteral("cameraViewPlacement%1").arg(k));
    placeLayout->addWidget(new QLabel(tr(names[k])), k % 3, (k / 3) * 2);
    placeLayout->addWidget(placement_[k], k % 3, (k / 3) * 2 + 1);
  }
  placement_[2]->setValue(1.0);
  placement_[3]->setValue(180.0);
  ellipses_ = new QCheckBox(tr("1σ ellipses (× 20)"));
  ellipses_->setChecked(true);
  placeLayout->addWidget(ellipses_, 3, 0, 1, 4);
  lowerLayout->addWidget(place, 1);
  split->addWidget(lower);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 1);
  layout->addWidget(split, 1);
  status_ = new QLabel;
  status_->setObjectName("cameraViewStatus");
  layout->addWidget(status_);
  setWidget(body);

  // The worker: each snapshot posts one refresh unless one is already pending.
  session_ = std::make_unique<tb::CameraViewSession>(refreshLatest(this, [this] { refresh(); }));

  connect(cameraButton, &QPushButton::clicked, this, [this] {
    const QString f =
        QFileDialog::getOpenFileName(this, tr("Camera File"), QString(),
                                     tr("Camera files (*.yml *.yaml *.xml *.json);;All files (*)"));
    if (!f.isEmpty())
      loadCamera(f);
  });
  connect(patternsButton, &QPushButton::clicked, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, tr("LED Pattern File"), QString(),
                                                   tr("LED patterns (*.json);;All files (*)"));
    if (!f.isEmpty())
      loadPatterns(f);
  });
  connect(imageButton, &QPushButton::clicked, this, [this] {
    const QString f = QFileDialog::getOpenFileName(
        this, tr("Image"), QString(),
        tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff *.pgm *.ppm);;All files (*)"));
    if (!f.isEmpty())
      openImage(f);
  });
  connect(folderButton, &QPushButton::clicked, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Folder of Images"));
    if (!d.isEmpty())
      openFolder(d);
  });
  connect(back_, &QPushButton::clicked, this, [this] { step(-1); });
  connect(forward_, &QPushButton::clicked, this, [this] { step(1); });
  connect(play_, &QPushButton::toggled, this, [this](bool on) { setPlaying(on); });
  connect(liveButton, &QPushButton::clicked, this, [this] { openLive(liveSource_->text()); });
  connect(rendererButton, &QPushButton::clicked, this,
          [this] { openRenderer(static_cast<quint64>(seed_->value())); });
  connect(ellipses_, &QCheckBox::toggled, image_, &LedImageView::setEllipses);
  for (QDoubleSpinBox* b : placement_)
    connect(b, &QDoubleSpinBox::valueChanged, this, [this] { updateScene(); });
  refresh();  // the session's first snapshot: the built-in camera and patterns
}

CameraViewDock::~CameraViewDock() {
  if (scene_)
    scene_->setEstimatedVehicles({});
}

void CameraViewDock::setSceneView(SceneView* view) {
  if (scene_ && scene_ != view)
    scene_->setEstimatedVehicles({});
  scene_ = view;
  updateScene();
}

void CameraViewDock::loadCamera(const QString& path) {
  session_->loadCamera(path.toStdString());
}
void CameraViewDock::loadPatterns(const QString& path) {
  session_->loadPatterns(path.toStdString());
}
void CameraViewDock::openImage(const QString& path) {
  session_->openImage(path.toStdString());
}
void CameraViewDock::openFolder(const QString& path) {
  session_->openFolder(path.toStdString());
}
void CameraViewDock::openLive(const QString& source) {
  session_->openLive(source.trimmed().toStdString());
}
void CameraViewDock::openRenderer(quint64 seed) {
  session_->openRenderer(seed);
}
void CameraViewDock::step(int delta) {
  session_->step(delta);
}
void CameraViewDock::setPlaying(bool playing) {
  session_->setPlaying(playing);
}
void CameraViewDock::setFrameInterval(double seconds) {
  session_->setFrameInterval(seconds);
}
void CameraViewDock::closeSource() {
  session_->closeSource();
}

Eigen::Isometry3d CameraViewDock::cameraPlacement() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() =
      Eigen::Vector3d(placement_[0]->value(), placement_[1]->value(), placement_[2]->value());
  T.linear() = fromRollPitchYaw(
      Eigen::Vector3d(placement_[3]->value(), placement_[4]->value(), placement_[5]->value()) *
      kDeg);
  return T;
}

void CameraViewDock::setCameraPlacement(const Eigen::Vector3d& position,
                                        const Eigen::Vector3d& rpyDegrees) {
  for (int k = 0; k < 3; ++k) {
    const QSignalBlocker b0(placement_[k]), b1(placement_[k + 3]);
    placement_[k]->setValue(position[k]);
    placement_[k + 3]->setValue(rpyDegrees[k]);
  }
  updateScene();
}

std::vector<SceneView::EstimatedVehicle> CameraViewDock::sceneVehicles() const {
  std::vector<SceneView::EstimatedVehicle> out;
  if (!shown_)
    return out;
  const Eigen::Isometry3d camera = cameraPlacement();
  for (std::size_t v = 0; v < shown_->vehicles.size() && v < shown_->patterns.size(); ++v) {
    const tb::PoseEstimate& e = shown_->vehicles[v].estimate;
    if (!e.found())
      continue;
    Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
    body.linear() = e.R;
    body.translation() = e.t;
    out.push_back({QString::fromStdString(e.vehicle), camera * body, shown_->patterns[v].leds});
  }
  return out;
}

void CameraViewDock::updateScene() {
  if (scene_)
    scene_->setEstimatedVehicles(sceneVehicles(), cameraPlacement());
}

void CameraViewDock::refresh() {
  const auto s = session_->snapshot();
  if (!s || (shown_ && shown_->serial == s->serial))
    return;
  shown_ = s;
  errors_.show(this, tr("Camera View"), s->errors);

  cameraLabel_->setText(tr("%1 — %2×%3, fx %4 px")
                            .arg(QString::fromStdString(s->cameraLabel))
                            .arg(s->camera.width)
                            .arg(s->camera.height)
                            .arg(s->camera.K(0, 0), 0, 'f', 1));
  QStringList names;
  for (const auto& p : s->patterns)
    names << QString::fromStdString(p.name);
  patternsLabel_->setText(
      tr("%1 — %2").arg(QString::fromStdString(s->patternsLabel), names.join(", ")));
  const bool folder = s->source == tb::CameraViewSource::Folder;
  const bool renderer = s->source == tb::CameraViewSource::Renderer;
  back_->setEnabled(folder && s->folderIndex > 0);
  forward_->setEnabled((folder && s->folderIndex + 1 < s->folderCount) || renderer);
  play_->setEnabled(folder || renderer);
  {
    const QSignalBlocker block(play_);
    play_->setChecked(s->playing);
    play_->setText(s->playing ? tr("Pause") : tr("Play"));
  }
  image_->setFrame(s);

  QStringList text;
  for (const tb::CameraViewVehicle& v : s->vehicles) {
    const tb::PoseEstimate& e = v.estimate;
    const QString name = QString::fromStdString(e.vehicle);
    if (!e.found()) {
      text << tr("%1: no pose: %2").arg(name, QString::fromStdString(e.reason));
      continue;
    }
    text << tr("%1 (%2): %3 LEDs, RMS %4 px")
                .arg(name, v.tracked ? tr("tracked") : tr("cold start"))
                .arg(e.inliers)
                .arg(e.rmsPx, 0, 'f', 2);
    text << tr("  x %1 ± %2 mm, y %3 ± %4 mm, z %5 ± %6 mm")
                .arg(n(e.t.x() * 1e3, 1), n(v.sigmaPositionMm.x(), 2), n(e.t.y() * 1e3, 1),
                     n(v.sigmaPositionMm.y(), 2), n(e.t.z() * 1e3, 1), n(v.sigmaPositionMm.z(), 2));
    text << tr("  roll %1°, pitch %2°, yaw %3° (1σ about the camera axes %4°, %5°, %6°)")
                .arg(n(v.rollPitchYawDeg.x(), 2), n(v.rollPitchYawDeg.y(), 2),
                     n(v.rollPitchYawDeg.z(), 2), n(v.sigmaAttitudeDeg.x(), 3),
                     n(v.sigmaAttitudeDeg.y(), 3), n(v.sigmaAttitudeDeg.z(), 3));
    if (v.truth) {
      const Eigen::Vector3d d = (e.t - v.truth->t) * 1e3;
      text << tr("  renderer's truth: off by (%1, %2, %3) mm")
                  .arg(n(d.x(), 2), n(d.y(), 2), n(d.z(), 2));
    }
  }
  poseText_ = text.join('\n');
  poses_->setPlainText(
      poseText_.isEmpty()
          ? tr("Camera frame: OpenCV axes (x right, y down, z forward); body → camera.")
          : poseText_);
  status_->setText(QString::fromStdString(s->status));
  updateScene();
  emit updated();
}

}  // namespace cubeplan::widgets
