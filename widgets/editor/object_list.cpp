#include "widgets/editor/object_list.hpp"

#include <QFileInfo>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QPushButton>
#include <QTreeWidget>
#include <QVBoxLayout>

#include "widgets/editor/mesh_import_dialog.hpp"
#include "widgets/editor/mission_document.hpp"

namespace cubeplan::widgets {

namespace {

constexpr int kRefRole = Qt::UserRole;        // ObjectRef::Kind
constexpr int kIndexRole = Qt::UserRole + 1;  // obstacle index

QString describe(const scene::ObstacleSpec& o) {
  switch (o.shape) {
    case scene::ObstacleSpec::Shape::Box:
      return QObject::tr("box %1 × %2 × %3 m")
          .arg(o.size.x(), 0, 'g', 4)
          .arg(o.size.y(), 0, 'g', 4)
          .arg(o.size.z(), 0, 'g', 4);
    case scene::ObstacleSpec::Shape::Sphere:
      return QObject::tr("sphere r = %1 m").arg(o.radius, 0, 'g', 4);
    case scene::ObstacleSpec::Shape::Mesh:
      return QObject::tr("mesh %1 × %2")
          .arg(QFileInfo(QString::fromStdString(o.mesh)).fileName())
          .arg(o.scale, 0, 'g', 6);
  }
  return {};
}

QString formatPosition(const Eigen::Vector3d& p) {
  return QStringLiteral("(%1, %2, %3) m")
      .arg(p.x(), 0, 'g', 4)
      .arg(p.y(), 0, 'g', 4)
      .arg(p.z(), 0, 'g', 4);
}

}  // namespace

ObjectList::ObjectList(MissionDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  setObjectName("objectList");
  auto* column = new QVBoxLayout(this);
  tree_ = new QTreeWidget(this);
  tree_->setObjectName("objects");
  tree_->setColumnCount(2);
  tree_->setHeaderLabels({tr("Object"), tr("Shape / position")});
  tree_->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  tree_->setSelectionMode(QAbstractItemView::SingleSelection);
  tree_->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed);
  column->addWidget(tree_, 1);

  auto* buttons = new QHBoxLayout();
  auto* addBox = new QPushButton(tr("Add box"), this);
  addBox->setObjectName("addBox");
  addBox->setToolTip(tr("Add a 0.2 m box beside the start–goal line"));
  auto* addSphere = new QPushButton(tr("Add sphere"), this);
  addSphere->setObjectName("addSphere");
  addSphere->setToolTip(tr("Add a sphere of radius 0.15 m beside the start–goal line"));
  auto* importMesh = new QPushButton(tr("Import mesh…"), this);
  importMesh->setObjectName("importMesh");
  importMesh->setToolTip(tr("Add an obstacle from a mesh file (OBJ, STL, PLY, OFF, glTF, 3DS)"));
  delete_ = new QPushButton(tr("Delete"), this);
  delete_->setObjectName("deleteObstacle");
  delete_->setToolTip(tr("Delete the selected obstacle"));
  for (QPushButton* b : {addBox, addSphere, importMesh, delete_}) {
    buttons->addWidget(b);
  }
  column->addLayout(buttons);

  connect(addBox, &QPushButton::clicked, this, [this] { doc_->addBox(); });
  connect(addSphere, &QPushButton::clicked, this, [this] { doc_->addSphere(); });
  connect(importMesh, &QPushButton::clicked, this,
          [this] { MeshImportDialog::importInto(doc_, this); });
  connect(delete_, &QPushButton::clicked, this, [this] {
    const ObjectRef sel = doc_->selection();
    if (sel.kind == ObjectRef::Obstacle) {
      doc_->removeObstacle(sel.index);
    }
  });
  connect(tree_, &QTreeWidget::itemSelectionChanged, this, &ObjectList::itemSelected);
  connect(tree_, &QTreeWidget::itemChanged, this, &ObjectList::itemRenamed);
  connect(doc_, &MissionDocument::changed, this, &ObjectList::rebuild);
  connect(doc_, &MissionDocument::selectionChanged, this, &ObjectList::showSelection);
  rebuild();
}

void ObjectList::rebuild() {
  updating_ = true;
  const scene::Scenario& s = doc_->scenario();
  if (start_ == nullptr) {
    start_ = new QTreeWidgetItem(tree_, {tr("Start")});
    start_->setData(0, kRefRole, ObjectRef::Start);
    goal_ = new QTreeWidgetItem(tree_, {tr("Goal")});
    goal_->setData(0, kRefRole, ObjectRef::Goal);
    obstacles_ = new QTreeWidgetItem(tree_, {tr("Obstacles")});
    obstacles_->setData(0, kRefRole, ObjectRef::None);
    obstacles_->setFlags(Qt::ItemIsEnabled);
  }
  start_->setText(1, formatPosition(s.start.x));
  goal_->setText(1, formatPosition(s.goal.position));
  const int n = static_cast<int>(s.obstacles.size());
  while (obstacles_->childCount() > n) {
    delete obstacles_->takeChild(obstacles_->childCount() - 1);
  }
  while (obstacles_->childCount() < n) {
    auto* item = new QTreeWidgetItem(obstacles_);
    item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable | Qt::ItemIsEditable);
  }
  for (int i = 0; i < n; ++i) {
    QTreeWidgetItem* item = obstacles_->child(i);
    item->setText(0, QString::fromStdString(s.obstacles[i].name));
    item->setText(1, describe(s.obstacles[i]));
    item->setToolTip(1, formatPosition(s.obstacles[i].position));
    item->setData(0, kRefRole, ObjectRef::Obstacle);
    item->setData(0, kIndexRole, i);
  }
  obstacles_->setText(1, n == 0 ? tr("none") : tr("%n obstacle(s)", nullptr, n));
  obstacles_->setExpanded(true);
  updating_ = false;
  showSelection();
}

void ObjectList::showSelection() {
  updating_ = true;
  const ObjectRef sel = doc_->selection();
  QTreeWidgetItem* item = nullptr;
  if (sel.kind == ObjectRef::Start) {
    item = start_;
  } else if (sel.kind == ObjectRef::Goal) {
    item = goal_;
  } else if (sel.kind == ObjectRef::Obstacle && sel.index < obstacles_->childCount()) {
    item = obstacles_->child(sel.index);
  }
  tree_->clearSelection();
  if (item != nullptr) {
    item->setSelected(true);
    tree_->setCurrentItem(item);
  }
  delete_->setEnabled(sel.kind == ObjectRef::Obstacle);
  updating_ = false;
}

void ObjectList::itemSelected() {
  if (updating_) {
    return;
  }
  const QList<QTreeWidgetItem*> items = tree_->selectedItems();
  QTreeWidgetItem* item = items.isEmpty() ? nullptr : items.front();
  if (items.size() > 1 && items.contains(tree_->currentItem())) {
    item = tree_->currentItem();
  }
  ObjectRef ref;
  if (item != nullptr) {
    ref.kind = static_cast<ObjectRef::Kind>(item->data(0, kRefRole).toInt());
    if (ref.kind == ObjectRef::Obstacle) {
      ref.index = item->data(0, kIndexRole).toInt();
    }
  }
  doc_->setSelection(ref);
  delete_->setEnabled(doc_->selection().kind == ObjectRef::Obstacle);
}

void ObjectList::itemRenamed(QTreeWidgetItem* item, int column) {
  if (updating_ || column != 0 || item->parent() != obstacles_) {
    return;
  }
  const int index = item->data(0, kIndexRole).toInt();
  if (!doc_->renameObstacle(index, item->text(0).trimmed().toStdString())) {
    rebuild();  // empty or taken: back to the current name
  }
}

}  // namespace cubeplan::widgets
