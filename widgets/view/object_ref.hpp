#pragma once

#include <QMetaType>

namespace cubeplan::widgets {

/// An object of the scenario that can be picked, selected, moved and rotated in the views:
/// an obstacle (by its index in Scenario::obstacles), the start pose or the goal pose.
struct ObjectRef {
  enum Kind { None, Obstacle, Start, Goal };
  Kind kind = None;
  int index = -1;  ///< obstacle index; -1 for None, Start and Goal

  static ObjectRef obstacle(int i) { return {Obstacle, i}; }
  static ObjectRef start() { return {Start, -1}; }
  static ObjectRef goal() { return {Goal, -1}; }
  bool isNone() const { return kind == None; }
  friend bool operator==(const ObjectRef& a, const ObjectRef& b) {
    return a.kind == b.kind && (a.kind != Obstacle || a.index == b.index);
  }
  friend bool operator!=(const ObjectRef& a, const ObjectRef& b) { return !(a == b); }
};

}  // namespace cubeplan::widgets

Q_DECLARE_METATYPE(cubeplan::widgets::ObjectRef)
