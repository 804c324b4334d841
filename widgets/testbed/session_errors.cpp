#include "widgets/testbed/session_errors.hpp"

#include <QMessageBox>
#include <QMetaObject>
#include <QStringList>
#include <atomic>
#include <memory>

namespace cubeplan::widgets {

void openWarning(QWidget* parent, const QString& title, const QString& text) {
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, parent);
  box->setObjectName("errorMessage");
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
}

void SessionErrors::show(QWidget* parent, const QString& title,
                         const std::vector<std::string>& errors) {
  if (errors.size() < shown_)
    shown_ = 0;
  if (errors.size() == shown_)
    return;
  QStringList lines;
  for (std::size_t i = shown_; i < errors.size(); ++i)
    lines << QString::fromStdString(errors[i]);
  shown_ = errors.size();
  openWarning(parent, title,
              lines.size() == 1
                  ? lines.front()
                  : QObject::tr("%1 problems:\n%2").arg(lines.size()).arg(lines.join('\n')));
}

std::function<void()> refreshLatest(QObject* panel, std::function<void()> refresh) {
  auto pending = std::make_shared<std::atomic<bool>>(false);
  return [panel, pending, refresh = std::move(refresh)] {
    if (!pending->exchange(true)) {
      QMetaObject::invokeMethod(
          panel,
          [pending, refresh] {
            pending->store(false);
            refresh();
          },
          Qt::QueuedConnection);
    }
  };
}

}  // namespace cubeplan::widgets
