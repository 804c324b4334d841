#include "widgets/editor/mesh_import_dialog.hpp"

#include <Eigen/Geometry>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalBlocker>
#include <QVBoxLayout>
#include <exception>
#include <iterator>
#include <memory>
#include <numbers>

#include "scene/mesh.hpp"
#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/pose_fields.hpp"
#include "widgets/view/mesh_loader.hpp"

namespace cubeplan::widgets {

namespace {

struct Unit {
  const char* label;
  double scale;
};
const Unit kUnits[] = {{"m", 1.0}, {"mm", 1e-3}, {"cm", 1e-2}, {"km", 1e3}};
constexpr int kOtherUnit = 4;

struct UpAxis {
  const char* label;
  int axis;  ///< 0..5: +x, −x, +y, −y, +z, −z of the file
};
const UpAxis kUpAxes[] = {
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "+Z up (as the scene)"), 4},
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "+Y up (glTF, many OBJ/FBX exports)"),
     2},
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "−Y up"), 3},
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "+X up"), 0},
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "−X up"), 1},
    {QT_TRANSLATE_NOOP("cubeplan::widgets::MeshImportDialog", "−Z up"), 5},
};

}  // namespace

Eigen::Matrix3d upAxisRotation(int axis) {
  // A quarter or half turn that maps the file's axis to the scene's +z.
  const double q = std::numbers::pi / 2;
  switch (axis) {
    case 0:
      return Eigen::AngleAxisd(-q, Eigen::Vector3d::UnitY()).toRotationMatrix();
    case 1:
      return Eigen::AngleAxisd(q, Eigen::Vector3d::UnitY()).toRotationMatrix();
    case 2:
      return Eigen::AngleAxisd(q, Eigen::Vector3d::UnitX()).toRotationMatrix();
    case 3:
      return Eigen::AngleAxisd(-q, Eigen::Vector3d::UnitX()).toRotationMatrix();
    case 5:
      return Eigen::AngleAxisd(2 * q, Eigen::Vector3d::UnitX()).toRotationMatrix();
    default:
      return Eigen::Matrix3d::Identity();
  }
}

namespace {

const char* const kSuffixes[] = {"obj", "stl", "ply", "off", "gltf", "glb", "3ds"};

}  // namespace

MeshPreview previewOf(const MeshLoad& load) {
  MeshPreview p;
  p.path = QString::fromStdString(load.path);
  if (!load.mesh) {
    p.error = load.error;
    return p;
  }
  const scene::MeshImport& m = *load.mesh;
  p.ok = true;
  p.vertices = static_cast<int>(m.mesh.vertices.size());
  p.triangles = static_cast<int>(m.mesh.triangles.size());
  p.min = m.bounds.min();
  p.max = m.bounds.max();
  for (const std::string& w : m.warnings) {
    p.warnings << QString::fromStdString(w);
  }
  return p;
}

QString MeshImportDialog::fileFilter() {
  QStringList patterns;
  for (const char* s : kSuffixes) {
    patterns << QStringLiteral("*.%1").arg(QLatin1String(s));
  }
  return tr("Meshes (%1);;All files (*)").arg(patterns.join(' '));
}

bool MeshImportDialog::isMeshFile(const QString& path) {
  const QString suffix = QFileInfo(path).suffix().toLower();
  for (const char* s : kSuffixes) {
    if (suffix == QLatin1String(s)) {
      return true;
    }
  }
  return false;
}

MeshImportDialog::MeshImportDialog(QWidget* parent) : QDialog(parent) {
  setObjectName("meshImportDialog");
  setWindowTitle(tr("Import mesh obstacle"));
  auto* column = new QVBoxLayout(this);
  column->setSizeConstraint(QLayout::SetMinimumSize);  // grows when the error shows
  auto* form = new QFormLayout();
  column->addLayout(form);

  auto* fileRow = new QHBoxLayout();
  file_ = new QLineEdit(this);
  file_->setObjectName("file");
  file_->setPlaceholderText(tr("OBJ, STL, PLY, OFF, glTF/GLB or 3DS file"));
  auto* browse = new QPushButton(tr("Browse…"), this);
  browse->setObjectName("browse");
  fileRow->addWidget(file_, 1);
  fileRow->addWidget(browse);
  form->addRow(tr("File"), fileRow);

  auto* unitRow = new QHBoxLayout();
  units_ = new QComboBox(this);
  units_->setObjectName("units");
  for (const Unit& u : kUnits) {
    units_->addItem(QString::fromLatin1(u.label));
  }
  units_->addItem(tr("other scale"));
  units_->setToolTip(tr("The unit of the file's coordinates"));
  scale_ = makeSpinBox(1e-9, 1e9, 9, QString(), this);
  scale_->setObjectName("scale");
  scale_->setValue(1.0);
  scale_->setToolTip(tr("Metres per file unit"));
  unitRow->addWidget(units_);
  unitRow->addWidget(new QLabel(tr("scale"), this));
  unitRow->addWidget(scale_, 1);
  unitRow->addWidget(new QLabel(tr("m per unit"), this));
  form->addRow(tr("Units"), unitRow);

  position_ = new Vector3Edit("position", -1e7, 1e7, 4, QString(), this);
  position_->setSingleStep(0.01);
  form->addRow(tr("Position (m)"), position_);
  upAxis_ = new QComboBox(this);
  upAxis_->setObjectName("upAxis");
  for (const UpAxis& u : kUpAxes) {
    upAxis_->addItem(tr(u.label));
  }
  upAxis_->setToolTip(
      tr("The file's axis that points up in the scene (+z): many tools "
         "export Y-up models; choosing it sets the orientation below"));
  form->addRow(tr("Up axis"), upAxis_);
  orientation_ = new OrientationEdit("orientation", this);
  form->addRow(tr("Orientation"), orientation_);
  connect(upAxis_, &QComboBox::currentIndexChanged, this, [this](int i) {
    if (i >= 0 && i < static_cast<int>(std::size(kUpAxes))) {
      orientation_->setAttitude(upAxisRotation(kUpAxes[i].axis));
    }
  });

  previewLabel_ = new QLabel(tr("Choose a file."), this);
  previewLabel_->setObjectName("preview");
  previewLabel_->setWordWrap(true);
  column->addWidget(previewLabel_);
  busy_ = new QProgressBar(this);
  busy_->setObjectName("reading");
  busy_->setRange(0, 0);  // busy: the importer does not report progress
  busy_->setTextVisible(false);
  busy_->setMaximumHeight(8);
  busy_->hide();
  column->addWidget(busy_);
  error_ = new QLabel(this);
  error_->setObjectName("error");
  error_->setWordWrap(true);
  error_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  error_->setStyleSheet(QStringLiteral("color: #b00020;"));
  error_->hide();
  column->addWidget(error_);

  buttons_ = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
  buttons_->setObjectName("buttons");
  buttons_->button(QDialogButtonBox::Ok)->setText(tr("Add obstacle"));
  buttons_->button(QDialogButtonBox::Ok)->setEnabled(false);
  column->addWidget(buttons_);

  connect(buttons_, &QDialogButtonBox::accepted, this, &MeshImportDialog::accept);
  connect(buttons_, &QDialogButtonBox::rejected, this, &MeshImportDialog::reject);
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString f =
        QFileDialog::getOpenFileName(this, tr("Import mesh"), file_->text(), fileFilter());
    if (!f.isEmpty()) {
      setFile(f);
    }
  });
  connect(file_, &QLineEdit::editingFinished, this, [this] {
    const QString shown = reading() ? readingPath_ : preview_ ? preview_->path : QString();
    if (!(reading() || preview_) || shown != file_->text()) {
      startPreview();
    }
  });
  connect(units_, &QComboBox::currentIndexChanged, this, [this](int i) {
    if (i < kOtherUnit) {
      const QSignalBlocker block(scale_);
      scale_->setValue(kUnits[i].scale);
    }
    scale_->setEnabled(i == kOtherUnit);
    showPreview();
  });
  scale_->setEnabled(false);
  connect(scale_, &QDoubleSpinBox::valueChanged, this, [this] { showPreview(); });
  loader_ = new MeshLoader(this);
  connect(loader_, &MeshLoader::loaded, this, &MeshImportDialog::previewArrived);
  resize(560, sizeHint().height());
}

void MeshImportDialog::setFile(const QString& path) {
  file_->setText(path);
  startPreview();
}

QString MeshImportDialog::file() const {
  return file_->text();
}

double MeshImportDialog::scale() const {
  return scale_->value();
}

void MeshImportDialog::setPosition(const Eigen::Vector3d& position) {
  position_->setValue(position);
}

bool MeshImportDialog::reading() const {
  return ticket_ != 0 && loader_->isPending(ticket_);
}

void MeshImportDialog::startPreview() {
  preview_.reset();
  buttons_->button(QDialogButtonBox::Ok)->setEnabled(false);
  error_->hide();
  loader_->cancel(ticket_);  // a read of the file chosen before is no longer wanted
  ticket_ = 0;
  const QString path = file_->text();
  if (path.isEmpty()) {
    busy_->hide();
    previewLabel_->setText(tr("Choose a file."));
    return;
  }
  previewLabel_->setText(tr("Reading %1…").arg(QFileInfo(path).fileName()));
  busy_->show();
  // The import may take seconds for a large mesh (or hang until the importer's timeout):
  // a loader thread reads it; the dialog stays responsive, and Cancel closes it at once.
  readingPath_ = path;
  ticket_ = loader_->load(path.toStdString(), 1.0);
}

void MeshImportDialog::previewArrived(const MeshLoad& load) {
  if (load.ticket != ticket_) {
    return;
  }
  busy_->hide();
  preview_ = previewOf(load);
  showPreview();
  emit previewReady();
}

void MeshImportDialog::showPreview() {
  if (!preview_) {
    return;
  }
  const MeshPreview& p = *preview_;
  buttons_->button(QDialogButtonBox::Ok)->setEnabled(p.ok);
  if (!p.ok) {
    previewLabel_->setText(tr("Nothing can be added from this file."));
    error_->setText(p.error + "\n" +
                    tr("Choose another file, or repair or re-export this one (e.g. as binary "
                       "STL or OBJ)."));
    error_->show();
    fitHeight();
    return;
  }
  error_->hide();
  const double s = scale_->value();
  const Eigen::Vector3d e = (p.max - p.min) * s;
  QString text = tr("%1 triangles, %2 vertices. Extents %3 × %4 × %5 m at %6 m per unit; "
                    "bounds (%7, %8, %9) to (%10, %11, %12) m about the mesh origin.")
                     .arg(p.triangles)
                     .arg(p.vertices)
                     .arg(e.x(), 0, 'g', 4)
                     .arg(e.y(), 0, 'g', 4)
                     .arg(e.z(), 0, 'g', 4)
                     .arg(s, 0, 'g', 6)
                     .arg(p.min.x() * s, 0, 'g', 4)
                     .arg(p.min.y() * s, 0, 'g', 4)
                     .arg(p.min.z() * s, 0, 'g', 4)
                     .arg(p.max.x() * s, 0, 'g', 4)
                     .arg(p.max.y() * s, 0, 'g', 4)
                     .arg(p.max.z() * s, 0, 'g', 4);
  for (const QString& w : p.warnings) {
    text += "\n" + tr("Note: %1").arg(w);
  }
  previewLabel_->setText(text);
  fitHeight();
}

void MeshImportDialog::fitHeight() {
  // Word-wrapped labels need the height for the dialog's width, which the minimum size
  // of the layout does not include.
  layout()->activate();
  const int h = layout()->hasHeightForWidth() ? layout()->totalHeightForWidth(width())
                                              : layout()->totalSizeHint().height();
  if (height() < h) {
    resize(width(), h);
  }
}

std::optional<scene::ObstacleSpec> MeshImportDialog::obstacle() const {
  if (!preview_ || !preview_->ok) {
    return std::nullopt;
  }
  scene::ObstacleSpec o;
  o.shape = scene::ObstacleSpec::Shape::Mesh;
  const QFileInfo info(preview_->path);
  o.name = info.completeBaseName().toStdString();
  o.mesh = info.absoluteFilePath().toStdString();
  o.meshResolved = o.mesh;
  o.scale = scale_->value();
  o.position = position_->value();
  o.orientation = Eigen::Quaterniond(orientation_->attitude());
  return o;
}

void MeshImportDialog::accept() {
  if (!obstacle()) {
    return;  // no successful preview: nothing to add
  }
  QDialog::accept();
}

int MeshImportDialog::importInto(MissionDocument* document, QWidget* parent, const QString& file) {
  QString path = file;
  if (path.isEmpty()) {
    path = QFileDialog::getOpenFileName(parent, tr("Import mesh"), QString(), fileFilter());
    if (path.isEmpty()) {
      return -1;
    }
  }
  MeshImportDialog dialog(parent);
  dialog.setFile(path);
  if (dialog.exec() != QDialog::Accepted) {
    return -1;
  }
  const std::optional<scene::ObstacleSpec> o = dialog.obstacle();
  return o ? document->addObstacle(*o) : -1;
}

}  // namespace cubeplan::widgets
