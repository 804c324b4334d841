#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <QString>

class QObject;
class QWidget;

namespace cubeplan::widgets {

/// Opens a warning box (object name "errorMessage") that does not block: the panel's
/// session keeps running behind it. The box deletes itself when closed.
void openWarning(QWidget* parent, const QString& title, const QString& text);

/// The errors a testbed session has reported (its snapshots carry them all, oldest first)
/// that the panel has not shown yet. Each new one is shown once, in one warning box per
/// snapshot; a session that starts over (fewer errors than were shown) is shown from its
/// first error again.
class SessionErrors {
 public:
  void show(QWidget* parent, const QString& title, const std::vector<std::string>& errors);

 private:
  std::size_t shown_ = 0;
};

/// The callback a panel gives its testbed session (called on the session's worker after
/// each snapshot): posts one call of `refresh` to `panel`'s thread unless one is already
/// pending, so the GUI handles the latest snapshot and skips those it had no time for. A
/// call still queued when the panel is destroyed is dropped with it (Qt's rule for a
/// destroyed context object).
std::function<void()> refreshLatest(QObject* panel, std::function<void()> refresh);

}  // namespace cubeplan::widgets
