#pragma once

#include <Eigen/Core>
#include <QDialog>
#include <QString>
#include <QStringList>
#include <cstdint>
#include <optional>

#include "scene/scenario.hpp"

class QComboBox;
class QDialogButtonBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QProgressBar;

namespace cubeplan::widgets {

class MissionDocument;
class OrientationEdit;
class Vector3Edit;

/// What importing a mesh file found (scene::importMesh at scale 1): the triangle count
/// and bounds in file units, the importer's notes, or its error message.
struct MeshPreview {
  QString path;
  bool ok = false;
  QString error;  ///< scene::MeshError's message when !ok
  int vertices = 0;
  int triangles = 0;
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< bounds in file units
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  QStringList warnings;
};

class MeshLoader;
struct MeshLoad;

/// The preview of a load of `load.path` at scale 1 (MeshLoader's result).
MeshPreview previewOf(const MeshLoad& load);

/// The rotation (obstacle axes → frame axes) that turns the file's axis `axis` (0..5:
/// +x, −x, +y, −y, +z, −z) to the scene's +z (identity for +z).
Eigen::Matrix3d upAxisRotation(int axis);

/// Adds a mesh obstacle: the file, its units (m, mm, km or a scale in metres per unit),
/// its position and orientation. The file is read by a MeshLoader thread for a preview
/// (triangle and vertex count, extents in metres at the chosen scale, notes such as an
/// open surface); meanwhile the dialog says "Reading <file>…" with a busy bar and stays
/// responsive: Cancel closes it at once (the read's result is dropped), another file
/// replaces the read. A file the importer rejects shows scene::MeshError's message, and
/// OK stays disabled, so nothing can be added from it.
///
/// The up-axis choice ("upAxis": +Z, +Y, −Y, +X, −X, −Z) sets the orientation so that a
/// model drawn Y-up stands upright in the scene's z-up frame.
///
/// Object names: "file", "browse", "units", "upAxis", "scale", "position{X,Y,Z}", "orientation…",
/// "preview", "reading" (the busy bar), "error", "buttons".
class MeshImportDialog : public QDialog {
  Q_OBJECT

 public:
  explicit MeshImportDialog(QWidget* parent = nullptr);

  /// Sets the file and starts its preview.
  void setFile(const QString& path);
  QString file() const;
  /// Metres per file unit.
  double scale() const;
  void setPosition(const Eigen::Vector3d& position);
  /// The preview of the current file, once it has arrived.
  const std::optional<MeshPreview>& preview() const { return preview_; }
  /// True while the current file is being read.
  bool reading() const;
  /// The obstacle to add; std::nullopt until a preview succeeded.
  std::optional<scene::ObstacleSpec> obstacle() const;

  /// Accepts only with a successful preview.
  void accept() override;

  /// Runs the dialog (starting with `file` when given, else asking for one) and adds the
  /// obstacle to `document`. Returns the new obstacle's index, or −1 when cancelled.
  static int importInto(MissionDocument* document, QWidget* parent, const QString& file = {});

  /// File dialog filter for the formats the importer reads.
  static QString fileFilter();
  /// True when the file's suffix is one of those formats.
  static bool isMeshFile(const QString& path);

 signals:
  /// The preview of the current file arrived (check preview()).
  void previewReady();

 private:
  void startPreview();
  void previewArrived(const MeshLoad& load);
  void showPreview();
  void fitHeight();

  QLineEdit* file_ = nullptr;
  QComboBox* units_ = nullptr;
  QComboBox* upAxis_ = nullptr;
  QDoubleSpinBox* scale_ = nullptr;
  Vector3Edit* position_ = nullptr;
  OrientationEdit* orientation_ = nullptr;
  QLabel* previewLabel_ = nullptr;
  QProgressBar* busy_ = nullptr;
  QLabel* error_ = nullptr;
  QDialogButtonBox* buttons_ = nullptr;
  MeshLoader* loader_ = nullptr;
  std::uint64_t ticket_ = 0;  // the load of the current file (0: none)
  QString readingPath_;       // its path
  std::optional<MeshPreview> preview_;
};

}  // namespace cubeplan::widgets
