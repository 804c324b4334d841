#pragma once

#include <QWidget>

class QPushButton;
class QTreeWidget;
class QTreeWidgetItem;

namespace cubeplan::widgets {

class MissionDocument;

/// The objects of a mission as a tree: Start, Goal and the obstacles (name, shape and
/// size). Selecting an item selects the object in the document (and so in the view);
/// double-clicking an obstacle renames it. Buttons: Add box, Add sphere, Import mesh…
/// (MeshImportDialog), Delete (the selected obstacle). Object names: "objects" (the tree),
/// "addBox", "addSphere", "importMesh", "deleteObstacle".
class ObjectList : public QWidget {
  Q_OBJECT

 public:
  explicit ObjectList(MissionDocument* document, QWidget* parent = nullptr);

 private:
  void rebuild();
  void showSelection();
  void itemSelected();
  void itemRenamed(QTreeWidgetItem* item, int column);

  MissionDocument* doc_;
  QTreeWidget* tree_ = nullptr;
  QTreeWidgetItem* start_ = nullptr;
  QTreeWidgetItem* goal_ = nullptr;
  QTreeWidgetItem* obstacles_ = nullptr;
  QPushButton* delete_ = nullptr;
  bool updating_ = false;
};

}  // namespace cubeplan::widgets
