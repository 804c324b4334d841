#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>

/// The two ends of a testbed worker thread (the calibration and camera-view sessions):
/// commands in, the latest read-only snapshot out.
namespace cubeplan::testbed {

/// Commands for a worker and its latest published snapshot.
///
/// Thread-safety: post(), busy() and latest() may be called from any thread; take() and
/// publish() from the worker only.
template <class State, class Snapshot>
class WorkerMailbox {
 public:
  using Command = std::function<void(State&)>;
  using Clock = std::chrono::steady_clock;

  explicit WorkerMailbox(std::shared_ptr<const Snapshot> first) : snapshot_(std::move(first)) {}

  void post(Command command) {
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(command));
    }
    wake_.notify_all();
  }

  /// Wakes a worker waiting in take() (after its stop was requested).
  void wake() { wake_.notify_all(); }

  /// The next command. `wait` false: returns at once; otherwise waits for one until
  /// `until` (when given) or a stop request. nullopt when none arrived.
  std::optional<Command> take(std::stop_token stop, bool wait,
                              std::optional<Clock::time_point> until = std::nullopt) {
    std::unique_lock lock(mutex_);
    const auto ready = [&] { return !queue_.empty(); };
    if (wait && until)
      wake_.wait_until(lock, stop, *until, ready);
    else if (wait)
      wake_.wait(lock, stop, ready);
    if (stop.stop_requested() || queue_.empty())
      return std::nullopt;
    Command command = std::move(queue_.front());
    queue_.pop_front();
    return command;
  }

  /// Commands are waiting.
  bool busy() const {
    std::lock_guard lock(mutex_);
    return !queue_.empty();
  }

  void publish(std::shared_ptr<const Snapshot> snapshot) {
    std::lock_guard lock(mutex_);
    snapshot_ = std::move(snapshot);
  }

  std::shared_ptr<const Snapshot> latest() const {
    std::lock_guard lock(mutex_);
    return snapshot_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable_any wake_;
  std::deque<Command> queue_;
  std::shared_ptr<const Snapshot> snapshot_;
};

}  // namespace cubeplan::testbed
