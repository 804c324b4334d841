#include "widgets/testbed/calibration_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollBar>
#include <QSpinBox>
#include <QSplitter>
#include <QTableWidget>
#include <QTextBrowser>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "testbed/camera_file.hpp"

namespace cubeplan::widgets {

namespace tb = cubeplan::testbed;

namespace {

QImage toQImage(const tb::Image& image) {
  if (image.empty())
    return {};
  const QImage::Format format =
      image.channels == 3 ? QImage::Format_BGR888 : QImage::Format_Grayscale8;
  return QImage(image.pixels.data(), image.width, image.height, image.width * image.channels,
                format)
      .copy();
}

std::vector<QPointF> toPoints(const tb::Detection& d) {
  std::vector<QPointF> p;
  for (const auto& q : d.points)
    p.emplace_back(q.x(), q.y());
  return p;
}

/// The largest rectangle of `size`'s aspect inside `area`, centred.
QRectF fit(QSizeF size, const QRectF& area) {
  if (size.isEmpty())
    return area;
  const double s = std::min(area.width() / size.width(), area.height() / size.height());
  const QSizeF scaled = size * s;
  return QRectF(area.center() - QPointF(scaled.width() / 2, scaled.height() / 2), scaled);
}

QString estimate(const char* name, const tb::Estimate& e, int digits) {
  const QString v = QString::number(e.value, 'f', digits);
  if (e.halfWidth > 0.0)
    return QStringLiteral("%1 = %2 ± %3").arg(name, v, QString::number(e.halfWidth, 'g', 3));
  return QStringLiteral("%1 = %2 (fixed)").arg(name, v);
}

QString barStyle(double fraction) {
  // Red (0) to green (1), as ROS's calibrator colours its bars.
  const QColor c = QColor::fromHsvF(0.33 * std::clamp(fraction, 0.0, 1.0), 0.8, 0.85);
  return QStringLiteral("QProgressBar::chunk { background-color: %1; }").arg(c.name());
}

}  // namespace

// --- BoardImageView ---

BoardImageView::BoardImageView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(240, 180);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void BoardImageView::setImage(const QImage& image, const std::vector<QPointF>& points, bool found) {
  image_ = image;
  points_ = points;
  found_ = found;
  update();
}

void BoardImageView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().window());
  if (image_.isNull()) {
    p.drawText(rect(), Qt::AlignCenter, tr("Add images or open a camera"));
    return;
  }
  p.setRenderHint(QPainter::Antialiasing);
  p.setRenderHint(QPainter::SmoothPixmapTransform);
  const QRectF target = fit(image_.size(), rect());
  p.drawImage(target, image_);
  if (points_.empty())
    return;
  const double s = target.width() / image_.width();
  auto map = [&](const QPointF& q) { return target.topLeft() + (q + QPointF(0.5, 0.5)) * s; };
  p.setPen(QPen(found_ ? QColor(0, 200, 0) : QColor(220, 0, 0), 1.5));
  for (std::size_t i = 1; i < points_.size(); ++i)
    p.drawLine(map(points_[i - 1]), map(points_[i]));
  for (const auto& q : points_)
    p.drawEllipse(map(q), 3.0, 3.0);
  p.setPen(QPen(QColor(255, 140, 0), 2.0));
  p.drawEllipse(map(points_.front()), 7.0, 7.0);
}

// --- CoverageMap ---

CoverageMap::CoverageMap(QWidget* parent) : QWidget(parent) {
  setMinimumSize(160, 120);
  setToolTip(
      tr("Corners of every view in a 10 × 10 grid (OpenCV interactive-calibration's "
         "coverage); dark cells have none"));
}

void CoverageMap::setCoverage(const tb::Coverage& coverage, const std::vector<QPointF>& points,
                              QSize imageSize) {
  coverage_ = coverage;
  points_ = points;
  imageSize_ = imageSize;
  update();
}

void CoverageMap::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(30, 30, 30));
  if (imageSize_.isEmpty())
    return;
  const QRectF target = fit(imageSize_, rect().adjusted(2, 2, -2, -2));
  const int most = std::max(1, *std::max_element(coverage_.counts.begin(), coverage_.counts.end()));
  const int g = tb::Coverage::kGrid;
  // Cells as OpenCV cuts them: width / 10 integer pixels (the last one takes the rest).
  const double cw = (imageSize_.width() / g) * target.width() / imageSize_.width();
  const double ch = (imageSize_.height() / g) * target.height() / imageSize_.height();
  for (int r = 0; r < g; ++r)
    for (int c = 0; c < g; ++c) {
      const int n = coverage_.counts[static_cast<std::size_t>(r * g + c)];
      const double w = c == g - 1 ? target.width() - c * cw : cw;
      const double h = r == g - 1 ? target.height() - r * ch : ch;
      const QRectF cell(target.left() + c * cw, target.top() + r * ch, w, h);
      p.fillRect(cell, n == 0 ? QColor(45, 20, 20)
                              : QColor::fromHsvF(0.33 * n / most, 0.7, 0.35 + 0.4 * n / most));
      p.setPen(QColor(70, 70, 70));
      p.drawRect(cell);
    }
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(255, 255, 255, 170));
  const double s = target.width() / imageSize_.width();
  for (const auto& q : points_)
    p.drawEllipse(target.topLeft() + q * s, 1.3, 1.3);
}

// --- CalibrationPanel ---

CalibrationPanel::CalibrationPanel(QWidget* parent) : QWidget(parent) {
  setWindowTitle(tr("Camera Calibration"));

  // Board and flags.
  pattern_ = new QComboBox;
  pattern_->setObjectName("calibrationPattern");
  pattern_->addItem(tr("Chessboard (inner corners)"));
  pattern_->addItem(tr("Asymmetric circles grid"));
  boardWidth_ = new QSpinBox;
  boardWidth_->setObjectName("calibrationBoardWidth");
  boardWidth_->setRange(2, 200);
  boardWidth_->setValue(9);
  boardHeight_ = new QSpinBox;
  boardHeight_->setObjectName("calibrationBoardHeight");
  boardHeight_->setRange(2, 200);
  boardHeight_->setValue(6);
  square_ = new QDoubleSpinBox;
  square_->setObjectName("calibrationSquare");
  square_->setRange(0.1, 1000.0);
  square_->setDecimals(2);
  square_->setValue(25.0);
  square_->setSuffix(tr(" mm"));
  auto* boardRow = new QHBoxLayout;
  boardRow->addWidget(pattern_);
  boardRow->addWidget(boardWidth_);
  boardRow->addWidget(new QLabel(QStringLiteral("×")));
  boardRow->addWidget(boardHeight_);
  boardRow->addWidget(new QLabel(tr("spacing")));
  boardRow->addWidget(square_);
  boardRow->addStretch();
  fixAspect_ = new QCheckBox(tr("Fix aspect ratio"));
  zeroTangential_ = new QCheckBox(tr("Zero tangential"));
  fixK3_ = new QCheckBox(tr("Fix k3"));
  rational_ = new QCheckBox(tr("Rational model"));
  fixAspect_->setObjectName("flagFixAspectRatio");
  zeroTangential_->setObjectName("flagZeroTangential");
  fixK3_->setObjectName("flagFixK3");
  rational_->setObjectName("flagRationalModel");
  auto* flagRow = new QHBoxLayout;
  for (QCheckBox* b : {fixAspect_, zeroTangential_, fixK3_, rational_})
    flagRow->addWidget(b);
  flagRow->addStretch();

  // Sources and output.
  auto* addImages = new QPushButton(tr("Add Images…"));
  addImages->setObjectName("calibrationAddImages");
  auto* addFolder = new QPushButton(tr("Add Folder…"));
  addFolder->setObjectName("calibrationAddFolder");
  cameraSource_ = new QLineEdit(QStringLiteral("0"));
  cameraSource_->setObjectName("calibrationCameraSource");
  cameraSource_->setToolTip(tr("A device index (0, 1, …), a video file or a stream URL"));
  cameraSource_->setMaximumWidth(160);
  cameraButton_ = new QPushButton(tr("Open Camera"));
  cameraButton_->setObjectName("calibrationCamera");
  auto* clear = new QPushButton(tr("Clear"));
  clear->setObjectName("calibrationClear");
  saveButton_ = new QPushButton(tr("Save…"));
  saveButton_->setObjectName("calibrationSave");
  saveButton_->setToolTip(tr("Write camera.yml (OpenCV) and camera_info.yaml (ROS)"));
  saveButton_->setEnabled(false);
  auto* sourceRow = new QHBoxLayout;
  sourceRow->addWidget(addImages);
  sourceRow->addWidget(addFolder);
  sourceRow->addWidget(new QLabel(tr("Camera:")));
  sourceRow->addWidget(cameraSource_);
  sourceRow->addWidget(cameraButton_);
  sourceRow->addWidget(clear);
  sourceRow->addStretch();
  sourceRow->addWidget(saveButton_);

  // Image and coverage.
  image_ = new BoardImageView;
  image_->setObjectName("calibrationImage");
  undistorted_ = new QCheckBox(tr("Undistorted preview"));
  undistorted_->setObjectName("calibrationUndistorted");
  coverage_ = new CoverageMap;
  coverage_->setObjectName("calibrationCoverage");
  auto* barsBox = new QGroupBox(tr("ROS progress"));
  auto* barsLayout = new QFormLayout(barsBox);
  for (std::size_t i = 0; i < 4; ++i) {
    bars_[i] = new QProgressBar;
    bars_[i]->setObjectName(QStringLiteral("rosBar%1").arg(tb::kRosBarNames[i]));
    bars_[i]->setRange(0, 100);
    bars_[i]->setValue(0);
    bars_[i]->setStyleSheet(barStyle(0.0));
    barsLayout->addRow(tb::kRosBarNames[i], bars_[i]);
  }
  auto* right = new QVBoxLayout;
  right->addWidget(new QLabel(tr("Coverage")));
  right->addWidget(coverage_, 1);
  right->addWidget(barsBox);
  auto* imageColumn = new QVBoxLayout;
  imageColumn->addWidget(image_, 1);
  imageColumn->addWidget(undistorted_);
  auto* top = new QWidget;
  auto* topLayout = new QHBoxLayout(top);
  topLayout->setContentsMargins(0, 0, 0, 0);
  topLayout->addLayout(imageColumn, 3);
  topLayout->addLayout(right, 1);

  // Views, camera and verdicts.
  table_ = new QTableWidget(0, 8);
  table_->setObjectName("calibrationViews");
  table_->setHorizontalHeaderLabels({tr("View"), tr("RMS (px)"), tr("X"), tr("Y"), tr("Size"),
                                     tr("Skew"), tr("ROS keeps"), tr("Linearity (px)")});
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->setVisible(false);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  dropButton_ = new QPushButton(tr("Drop View and Recalibrate"));
  dropButton_->setObjectName("calibrationDropView");
  dropButton_->setEnabled(false);
  auto* viewsColumn = new QVBoxLayout;
  viewsColumn->addWidget(table_, 1);
  viewsColumn->addWidget(dropButton_);
  results_ = new QTextBrowser;
  results_->setObjectName("calibrationResults");
  results_->setOpenLinks(false);
  auto* bottom = new QWidget;
  auto* bottomLayout = new QHBoxLayout(bottom);
  bottomLayout->setContentsMargins(0, 0, 0, 0);
  bottomLayout->addLayout(viewsColumn, 1);
  bottomLayout->addWidget(results_, 1);

  auto* split = new QSplitter(Qt::Vertical);
  split->addWidget(top);
  split->addWidget(bottom);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  status_ = new QLabel;
  status_->setObjectName("calibrationStatus");

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(boardRow);
  layout->addLayout(flagRow);
  layout->addLayout(sourceRow);
  layout->addWidget(split, 1);
  layout->addWidget(status_);

  // The worker: each snapshot posts one refresh unless one is already pending.
  session_ = std::make_unique<tb::CalibrationSession>(refreshLatest(this, [this] { refresh(); }));
  applyBoard();
  applyFlags();

  connect(pattern_, &QComboBox::currentIndexChanged, this, &CalibrationPanel::applyBoard);
  connect(boardWidth_, &QSpinBox::valueChanged, this, &CalibrationPanel::applyBoard);
  connect(boardHeight_, &QSpinBox::valueChanged, this, &CalibrationPanel::applyBoard);
  connect(square_, &QDoubleSpinBox::valueChanged, this, &CalibrationPanel::applyBoard);
  for (QCheckBox* b : {fixAspect_, zeroTangential_, fixK3_, rational_})
    connect(b, &QCheckBox::toggled, this, &CalibrationPanel::applyFlags);
  connect(addImages, &QPushButton::clicked, this, &CalibrationPanel::chooseFiles);
  connect(addFolder, &QPushButton::clicked, this, &CalibrationPanel::chooseFolder);
  connect(cameraButton_, &QPushButton::clicked, this, &CalibrationPanel::toggleCamera);
  connect(clear, &QPushButton::clicked, this, [this] { session_->clear(); });
  connect(saveButton_, &QPushButton::clicked, this, &CalibrationPanel::chooseSaveFolder);
  connect(undistorted_, &QCheckBox::toggled, this, [this] {
    shown_.reset();  // redraw the same snapshot
    refresh();
  });
  connect(dropButton_, &QPushButton::clicked, this, [this] {
    const auto rows = table_->selectionModel()->selectedRows();
    if (!rows.isEmpty())
      dropView(rows.front().row());
  });
  connect(table_, &QTableWidget::itemSelectionChanged, this, [this] {
    const auto rows = table_->selectionModel()->selectedRows();
    dropButton_->setEnabled(!rows.isEmpty());
    if (!rows.isEmpty() && shown_ && rows.front().row() != shown_->selectedView)
      session_->selectView(static_cast<std::size_t>(rows.front().row()));
  });
}

CalibrationPanel::~CalibrationPanel() {
  session_.reset();
}

void CalibrationPanel::addFiles(const QStringList& paths) {
  std::vector<std::string> p;
  for (const QString& s : paths)
    p.push_back(s.toStdString());
  session_->addFiles(std::move(p));
}

void CalibrationPanel::dropView(int row) {
  if (row >= 0)
    session_->dropView(static_cast<std::size_t>(row));
}

void CalibrationPanel::applyBoard() {
  tb::Board b;
  b.kind =
      pattern_->currentIndex() == 1 ? tb::BoardKind::AsymmetricCircles : tb::BoardKind::Chessboard;
  b.width = boardWidth_->value();
  b.height = boardHeight_->value();
  b.spacing = square_->value() / 1000.0;
  session_->setBoard(b);
}

void CalibrationPanel::applyFlags() {
  tb::CalibrationFlags f;
  f.fixAspectRatio = fixAspect_->isChecked();
  f.zeroTangential = zeroTangential_->isChecked();
  f.fixK3 = fixK3_->isChecked();
  f.rationalModel = rational_->isChecked();
  session_->setFlags(f);
}

void CalibrationPanel::toggleCamera() {
  if (shown_ && shown_->cameraOpen)
    session_->closeCamera();
  else
    session_->openCamera(cameraSource_->text().trimmed().toStdString());
}

void CalibrationPanel::chooseFiles() {
  const QStringList files = QFileDialog::getOpenFileNames(
      this, tr("Add Calibration Images"), QString(),
      tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff *.pgm *.ppm);;All files (*)"));
  if (!files.isEmpty())
    addFiles(files);
}

void CalibrationPanel::chooseFolder() {
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Add a Folder of Images"));
  if (!dir.isEmpty())
    addFiles({dir});
}

void CalibrationPanel::chooseSaveFolder() {
  const QString dir =
      QFileDialog::getExistingDirectory(this, tr("Save camera.yml and camera_info.yaml into"));
  if (!dir.isEmpty())
    saveTo(dir);
}

bool CalibrationPanel::saveTo(const QString& directory) {
  auto fail = [this](const QString& message) {
    openWarning(this, tr("Camera Calibration"), message);
    return false;
  };
  if (!shown_ || !shown_->result)
    return fail(tr("There is no calibration to save yet: add at least 3 views with the board."));
  const QDir dir(directory);
  try {
    tb::writeOpenCvCameraFile(dir.filePath("camera.yml").toStdString(), shown_->result->camera,
                              shown_->result->record());
    tb::writeRosCameraInfo(dir.filePath("camera_info.yaml").toStdString(), shown_->result->camera);
  } catch (const tb::CameraFileError& e) {
    return fail(tr("Cannot save the calibration: %1").arg(QString::fromStdString(e.what())));
  }
  status_->setText(
      tr("Saved %1 and %2").arg(dir.filePath("camera.yml"), dir.filePath("camera_info.yaml")));
  return true;
}

void CalibrationPanel::fillTable(const tb::CalibrationSnapshot& s) {
  table_->setRowCount(static_cast<int>(s.views.size()));
  const std::size_t worst = s.result ? s.result->worstView() : s.views.size();
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    const auto& v = s.views[i];
    const int row = static_cast<int>(i);
    auto set = [&](int col, const QString& text) {
      auto* item = new QTableWidgetItem(text);
      if (i == worst)
        item->setForeground(QColor(200, 0, 0));
      table_->setItem(row, col, item);
    };
    set(0, QString::fromStdString(v.label) + (i == worst ? tr(" (worst)") : QString()));
    set(1, s.result && i < s.result->perViewRms.size()
               ? QString::number(s.result->perViewRms[i], 'f', 3)
               : QStringLiteral("–"));
    set(2, QString::number(v.metrics.x, 'f', 2));
    set(3, QString::number(v.metrics.y, 'f', 2));
    set(4, QString::number(v.metrics.size, 'f', 2));
    set(5, QString::number(v.metrics.skew, 'f', 2));
    set(6, i < s.ros.kept.size() && s.ros.kept[i] ? tr("yes") : tr("no (L1 ≤ 0.2)"));
    set(7, s.result && i < s.result->perViewLinearity.size()
               ? QString::number(s.result->perViewLinearity[i], 'f', 3)
               : QStringLiteral("–"));
  }
}

void CalibrationPanel::refresh() {
  const auto s = session_->snapshot();
  if (!s || (shown_ && shown_->serial == s->serial))
    return;
  shown_ = s;
  errors_.show(this, tr("Camera Calibration"), s->errors);

  // The image on show.
  const bool undistort = undistorted_->isChecked() && s->currentUndistorted;
  if (s->current) {
    if (undistort)
      image_->setImage(toQImage(*s->currentUndistorted), {}, false);
    else
      image_->setImage(toQImage(*s->current), toPoints(s->currentDetection),
                       s->currentDetection.found);
  } else {
    image_->setImage({}, {}, false);
  }
  undistorted_->setEnabled(s->result.has_value());

  // Coverage and bars.
  std::vector<QPointF> all;
  QSize size;
  for (const auto& v : s->views) {
    for (const auto& q : v.detection.points)
      all.emplace_back(q.x(), q.y());
    size = QSize(v.detection.imageWidth, v.detection.imageHeight);
  }
  coverage_->setCoverage(s->coverage, all, size);
  for (std::size_t i = 0; i < 4; ++i) {
    bars_[i]->setValue(static_cast<int>(std::lround(100.0 * s->ros.bars[i])));
    bars_[i]->setStyleSheet(barStyle(s->ros.bars[i]));
  }

  // The views (the list is rebuilt only when they or their RMS changed, not for every
  // live frame).
  const QSignalBlocker block(table_);
  const QString key =
      QStringLiteral("%1/%2/%3/%4")
          .arg(s->views.size())
          .arg(s->result ? s->result->rms : -1.0, 0, 'g', 17)
          .arg(s->views.empty() ? QString() : QString::fromStdString(s->views.back().label))
          .arg(s->views.empty() ? QString() : QString::fromStdString(s->views.front().label));
  if (key != tableKey_) {
    tableKey_ = key;
    fillTable(*s);
  }
  if (s->selectedView >= 0 && s->selectedView < table_->rowCount())
    table_->selectRow(s->selectedView);
  else
    table_->clearSelection();
  dropButton_->setEnabled(!table_->selectionModel()->selectedRows().isEmpty());

  // K, D and the verdicts.
  QStringList t;
  if (s->result) {
    const auto& r = *s->result;
    t << tr("RMS %1 px over %2 views (flags: %3)")
             .arg(r.rms, 0, 'f', 4)
             .arg(r.perViewRms.size())
             .arg(r.flags.names().empty() ? tr("none") : QString::fromStdString(r.flags.names()));
    t << tr("Linearity error (ROS): %1 px RMS distance of the undistorted corners from "
            "their rows' and columns' lines")
             .arg(r.linearity, 0, 'f', 3);
    t << tr("K, 95 % intervals:");
    t << "  " + estimate("fx", r.fx, 3) << "  " + estimate("fy", r.fy, 3)
      << "  " + estimate("cx", r.cx, 3) << "  " + estimate("cy", r.cy, 3);
    t << tr("D:");
    const char* names[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
    for (std::size_t i = 0; i < r.distortion.size() && i < 8; ++i)
      t << "  " + estimate(names[i], r.distortion[i], 6);
  } else {
    t << QString::fromStdString(s->calibrationProblem);
  }
  intrinsicsText_ = t.join('\n');
  // The two verdicts first, plainly; then K and D; then each rule's check.
  auto checks = [](const tb::Verdict& v, QString* plain) {
    *plain = QString::fromStdString(v.summary);
    QString html = "<ul>";
    for (const auto& c : v.checks) {
      *plain += '\n' + QString::fromStdString(c);
      html += "<li>" + QString::fromStdString(c).toHtmlEscaped() + "</li>";
    }
    return html + "</ul>";
  };
  QString details;
  QString summaries;
  if (s->interactiveVerdict) {
    details += "<p>" + tr("OpenCV interactive-calibration:") + "</p>" +
               checks(*s->interactiveVerdict, &interactiveText_);
    summaries += "<p><b>" + QString::fromStdString(s->interactiveVerdict->summary).toHtmlEscaped() +
                 "</b></p>";
  } else {
    interactiveText_ = tr("OpenCV interactive-calibration: no calibration yet.");
    summaries += "<p><b>" + interactiveText_.toHtmlEscaped() + "</b></p>";
  }
  details += "<p>" + tr("ROS camera_calibration:") + "</p>" + checks(s->rosVerdict, &rosText_);
  summaries +=
      "<p><b>" + QString::fromStdString(s->rosVerdict.summary).toHtmlEscaped() + "</b></p>";
  const QString html = summaries + "<pre>" + intrinsicsText_.toHtmlEscaped() + "</pre>" + details;
  const int scroll = results_->verticalScrollBar()->value();
  results_->setHtml(html);
  results_->verticalScrollBar()->setValue(scroll);
  saveButton_->setEnabled(s->result.has_value());
  cameraButton_->setText(s->cameraOpen ? tr("Close Camera") : tr("Open Camera"));
  status_->setText(QString::fromStdString(s->status) + (s->busy ? tr(" — working…") : QString()));
  emit updated();
}

}  // namespace cubeplan::widgets
