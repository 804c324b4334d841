#include "testbed/calibration_session.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <thread>

namespace tb = cubeplan::testbed;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CUBEPLAN_TEST_DATA) + "/calib";
const char* kNames[] = {"left01", "left02", "left03", "left04", "left05", "left06", "left07",
                        "left08", "left09", "left11", "left12", "left13", "left14"};

// Waits (at most a minute: a guard against a hang, not a speed requirement) for a
// snapshot that satisfies `done`.
std::shared_ptr<const tb::CalibrationSnapshot> waitFor(
    const tb::CalibrationSession& s,
    const std::function<bool(const tb::CalibrationSnapshot&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  for (;;) {
    auto snap = s.snapshot();
    if (done(*snap) || std::chrono::steady_clock::now() > deadline)
      return snap;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

// Files in, a calibration and both verdicts out; a missing file is reported by name and
// loses nothing else; dropping the worst view recalibrates.
TEST(CalibrationSession, FilesCalibrateAndDropAView) {
  std::atomic<int> callbacks{0};
  tb::CalibrationSession session([&] { ++callbacks; });
  std::vector<std::string> files;
  for (const char* n : kNames)
    files.push_back(kData + "/" + n + ".jpg");
  files.push_back(kData + "/left99.jpg");
  tb::CalibrationFlags flags;
  flags.fixAspectRatio = true;
  session.setFlags(flags);
  session.addFiles(files);
  auto s = waitFor(session, [](const auto& x) { return !x.busy && x.views.size() == 13; });
  ASSERT_EQ(s->views.size(), 13u);
  ASSERT_TRUE(s->result);
  EXPECT_NEAR(s->result->rms, 0.393, 0.02);
  EXPECT_EQ(s->views[s->result->worstView()].label, "left02.jpg");
  ASSERT_EQ(s->errors.size(), 1u);
  EXPECT_NE(s->errors[0].find("left99.jpg"), std::string::npos) << s->errors[0];
  ASSERT_TRUE(s->interactiveVerdict);
  EXPECT_FALSE(s->interactiveVerdict->enough);
  EXPECT_FALSE(s->rosVerdict.enough);
  EXPECT_TRUE(s->current);
  EXPECT_TRUE(s->currentUndistorted);
  EXPECT_GT(callbacks.load(), 0);

  const double before = s->result->rms;
  const auto serial = s->serial;
  session.dropView(s->result->worstView());
  s = waitFor(session, [&](const auto& x) { return x.serial > serial && !x.busy; });
  ASSERT_EQ(s->views.size(), 12u);
  ASSERT_TRUE(s->result);
  EXPECT_LT(s->result->rms, before - 0.05);
  for (const auto& v : s->views)
    EXPECT_NE(v.label, "left02.jpg");
}

namespace {

// Writes the chessboard set into `dir` (emptied first) as frame000.jpg, frame001.jpg, …,
// each view held for three frames, as a live source delivers a still board; returns how
// many views ROS's rule keeps from that sequence.
int liveSequence(const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  int frame = 0;
  std::vector<tb::ViewMetrics> metrics;
  const tb::Board board;
  for (const char* n : kNames) {
    const fs::path src = fs::path(kData) / (std::string(n) + ".jpg");
    metrics.push_back(tb::viewMetrics(tb::detectBoard(tb::readImage(src.string()), board), board));
    for (int k = 0; k < 3; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame%03d.jpg", frame++);
      fs::copy_file(src, dir / name);
    }
  }
  return tb::rosProgress(metrics).keptCount;
}

}  // namespace

// A live source (here an image sequence through cv::VideoCapture, each view held for
// three frames): a still board is captured when it is new by ROS's rule, so the session
// keeps exactly the views ROS's rule keeps from the same sequence.
TEST(CalibrationSession, LiveCaptureKeepsStillNovelViews) {
  const fs::path dir = fs::temp_directory_path() / "cubeplan-calibration-live";
  const int expected = liveSequence(dir);
  tb::CalibrationSession session;
  session.openCamera((dir / "frame%03d.jpg").string());
  auto s = waitFor(session, [](const auto& x) { return x.serial > 1 && !x.cameraOpen && !x.busy; });
  EXPECT_FALSE(s->cameraOpen);
  EXPECT_TRUE(s->errors.empty()) << s->errors.front();
  EXPECT_EQ(static_cast<int>(s->views.size()), expected);
  EXPECT_TRUE(s->result);
  EXPECT_NE(s->status.find("after 39 frames"), std::string::npos) << s->status;
  fs::remove_all(dir);
}

// interactive-calibration's cap on live views (here lowered from 30 to 4 so that 13
// images exceed it): never more than the cap kept, every view above it dropped by the
// rule, and what is kept plus what was dropped is at least what ROS's rule keeps from the
// sequence (novelty is judged against the views kept, fewer after a drop).
TEST(CalibrationSession, LiveCaptureCapsTheViews) {
  const fs::path dir = fs::temp_directory_path() / "cubeplan-calibration-cap";
  const int captured = liveSequence(dir);
  ASSERT_GT(captured, 4);
  tb::CalibrationSession session;
  session.setMaxLiveViews(4);
  session.openCamera((dir / "frame%03d.jpg").string());
  auto s = waitFor(session, [](const auto& x) { return x.serial > 1 && !x.cameraOpen && !x.busy; });
  EXPECT_TRUE(s->errors.empty()) << s->errors.front();
  EXPECT_EQ(s->views.size(), 4u);
  EXPECT_GE(static_cast<int>(s->droppedViews.size()), captured - 4);
  for (const auto& d : s->droppedViews)
    for (const auto& v : s->views)
      EXPECT_NE(d, v.label);
  EXPECT_TRUE(s->result);
  fs::remove_all(dir);
}

TEST(CalibrationSession, BadSourceIsReported) {
  tb::CalibrationSession session;
  session.openCamera("/nonexistent/video.avi");
  auto s = waitFor(session, [](const auto& x) { return !x.errors.empty(); });
  ASSERT_FALSE(s->errors.empty());
  EXPECT_NE(s->errors[0].find("/nonexistent/video.avi"), std::string::npos);
  EXPECT_FALSE(s->cameraOpen);
}

// Destroying a session with work queued returns promptly and runs no callback after.
TEST(CalibrationSession, DestroyMidRun) {
  std::atomic<bool> destroyed{false};
  std::atomic<bool> lateCallback{false};
  {
    tb::CalibrationSession session([&] {
      if (destroyed)
        lateCallback = true;
    });
    session.addFiles({kData + "/left01.jpg", kData + "/left02.jpg"});
    session.addFiles({kData + "/left03.jpg"});
  }
  destroyed = true;
  EXPECT_FALSE(lateCallback);
}
