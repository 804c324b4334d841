#pragma once

#include <QString>
#include <QWidget>
#include <limits>
#include <optional>
#include <vector>

#include "planner/thrusters.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QTableWidget;

namespace cubeplan::widgets {

class MissionDocument;
class Vector3Edit;

/// A custom thruster layout as the scenario format's vehicle.custom_layout holds it.
struct CustomLayout {
  std::vector<planner::Thruster> thrusters;
  std::optional<planner::AttitudeControl> acs;
  double maxRate = std::numeric_limits<double>::infinity();
};

/// Reads a custom layout from a JSON file: either a custom_layout object
/// ({"thrusters": [...], "acs": {...}, "max_rate": ...}, docs/scenario-format.md) or a
/// scenario file whose vehicle uses "custom". Throws DocumentError naming the file and the
/// field (as the scenario loader does) when it is not a valid layout.
CustomLayout loadCustomLayout(const QString& path);

/// The vehicle of the mission: thruster layout (ACS+Z, ACS±X, VACCO, T10, or a custom
/// layout loaded from a JSON file), its thrusters (position, direction, thrust range) and
/// actuator bounds, the rank of its allocation matrix, its actuation mode and, in plain
/// words, what it cannot do (ThrusterLayout::limitations()); mass, principal inertia and
/// box size.
///
/// Object names: "layout" (the combo), "loadCustom", "actuators" (the table), "modeLabel",
/// "rankLabel", "rateLabel", "limitations", "mass", "inertia{X,Y,Z}", "size{X,Y,Z}".
class VehiclePanel : public QWidget {
  Q_OBJECT

 public:
  explicit VehiclePanel(MissionDocument* document, QWidget* parent = nullptr);

  /// Loads a custom layout file into the document; on failure shows a dialog with the
  /// loader's message and returns false (the document is unchanged).
  bool loadCustomLayoutFile(const QString& path);

 private:
  void refresh();
  void layoutChosen(int index);
  void chooseCustomFile();

  MissionDocument* doc_;
  QComboBox* layout_ = nullptr;
  QPushButton* loadCustom_ = nullptr;
  QTableWidget* actuators_ = nullptr;
  QLabel* mode_ = nullptr;
  QLabel* rank_ = nullptr;
  QLabel* rate_ = nullptr;
  QLabel* limitations_ = nullptr;
  QDoubleSpinBox* mass_ = nullptr;
  Vector3Edit* inertia_ = nullptr;
  Vector3Edit* size_ = nullptr;
  bool updating_ = false;
};

}  // namespace cubeplan::widgets
