#include "testbed/camera_view_session.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

#include "planner/so3.hpp"

namespace tb = cubeplan::testbed;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CUBEPLAN_TEST_DATA) + "/vpe";

// Waits (at most a minute: a guard against a hang, not a speed requirement) for a
// snapshot that satisfies `done`.
std::shared_ptr<const tb::CameraViewSnapshot> waitFor(
    const tb::CameraViewSession& s,
    const std::function<bool(const tb::CameraViewSnapshot&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  for (;;) {
    auto snap = s.snapshot();
    if (done(*snap) || std::chrono::steady_clock::now() > deadline)
      return snap;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

// The renderer source: the first vehicle moving on its seeded path, tracked; each pose
// within the acceptance limits at 1 m (2× for one frame: 1 mm across, 8 mm in depth, 1°)
// of the renderer's truth, with a covariance whose 1σ is of the size of those errors.
TEST(CameraViewSession, RendererPosesMatchTheTruth) {
  tb::CameraViewSession session;
  session.setFrameInterval(0.005);
  session.openRenderer(7);
  auto s = waitFor(session, [](const auto& x) { return x.frames >= 20; });
  session.closeSource();
  ASSERT_GE(s->frames, 20);
  ASSERT_EQ(s->source, tb::CameraViewSource::Renderer);
  ASSERT_EQ(s->vehicles.size(), 2u);
  const tb::CameraViewVehicle& v = s->vehicles[0];
  ASSERT_TRUE(v.estimate.found()) << v.estimate.reason;
  ASSERT_TRUE(v.truth);
  EXPECT_TRUE(v.tracked);
  const Eigen::Vector3d e = v.estimate.t - v.truth->t;
  EXPECT_LT(std::hypot(e.x(), e.y()), 1e-3);
  EXPECT_LT(std::abs(e.z()), 8e-3);
  const double angle =
      cubeplan::planner::so3::log(v.estimate.R * v.truth->R.transpose()).norm() * 180 / M_PI;
  EXPECT_LT(angle, 1.0);
  EXPECT_GT(v.sigmaPositionMm.z(), 0.1);
  EXPECT_LT(v.sigmaPositionMm.z(), 10.0);
  EXPECT_EQ(v.reprojected.size(), 8u);
  EXPECT_EQ(v.ellipses.size(), 8u);
  EXPECT_GT(v.ellipses[0].a, 0.0);
  EXPECT_GE(v.ellipses[0].a, v.ellipses[0].b);
  EXPECT_GE(s->detection.spots.size(), 8u);
  // The vehicle not in view has no pose, and says why.
  EXPECT_FALSE(s->vehicles[1].estimate.found());
  EXPECT_FALSE(s->vehicles[1].estimate.reason.empty());
  // roll/pitch/yaw of the estimate rebuild R (z-y-x).
  const Eigen::Vector3d rpy = v.rollPitchYawDeg * M_PI / 180;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_LT((R - v.estimate.R).norm(), 1e-9);
}

// A bad camera file and a bad pattern file are reported by name and change nothing; the
// good ones are taken.
TEST(CameraViewSession, BadFilesKeepTheState) {
  const fs::path dir = fs::temp_directory_path() / "cubeplan-camera-view";
  fs::create_directories(dir);
  std::ofstream(dir / "bad.yml") << "%YAML:1.0\nimage_width: 640\n";
  tb::CameraViewSession session;
  session.loadCamera((dir / "bad.yml").string());
  session.loadPatterns((dir / "missing.json").string());
  auto s = waitFor(session, [](const auto& x) { return x.errors.size() >= 2; });
  ASSERT_EQ(s->errors.size(), 2u);
  EXPECT_NE(s->errors[0].find("bad.yml"), std::string::npos) << s->errors[0];
  EXPECT_NE(s->errors[1].find("missing.json"), std::string::npos) << s->errors[1];
  EXPECT_EQ(s->cameraLabel, "trial camera (built in)");
  EXPECT_EQ(s->patterns.size(), 2u);
  session.loadCamera(kData + "/camera.yml");
  session.loadPatterns(kData + "/leds.json");
  session.openFolder(kData);
  s = waitFor(session, [](const auto& x) { return x.source == tb::CameraViewSource::Folder; });
  EXPECT_EQ(s->errors.size(), 2u);
  EXPECT_EQ(s->cameraLabel, kData + "/camera.yml");
  EXPECT_EQ(s->folderCount, 4);  // black.png, frame0.png, frame1.png, frame2.png
  EXPECT_EQ(s->frameLabel, "black.png");
  ASSERT_EQ(s->vehicles.size(), 2u);
  EXPECT_EQ(s->vehicles[0].estimate.status, tb::PoseStatus::BlackImage);
  session.step(1);
  s = waitFor(session, [](const auto& x) { return x.frameLabel == "frame0.png"; });
  EXPECT_EQ(s->folderIndex, 1);
  EXPECT_TRUE(s->vehicles[0].estimate.found() || s->vehicles[1].estimate.found());
  session.openImage((dir / "nothing.png").string());
  s = waitFor(session, [](const auto& x) { return x.errors.size() >= 3; });
  EXPECT_NE(s->errors[2].find("nothing.png"), std::string::npos);
  EXPECT_EQ(s->source, tb::CameraViewSource::Folder);
  fs::remove_all(dir);
}

// Destroying a session that is playing returns promptly and runs no callback after.
TEST(CameraViewSession, DestroyWhilePlaying) {
  std::atomic<bool> destroyed{false};
  std::atomic<bool> late{false};
  {
    tb::CameraViewSession session([&] {
      if (destroyed)
        late = true;
    });
    session.openRenderer(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  destroyed = true;
  EXPECT_FALSE(late);
}
