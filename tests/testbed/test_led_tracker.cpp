// The LED pose estimation on rendered frames: accuracy, centroids, identification,
// clutter and occlusion, and "no pose" with the right reason for every bad frame.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>

#include "planner/so3.hpp"
#include "testbed/led_renderer.hpp"
#include "testbed/led_tracker.hpp"
#include "testbed/led_trials.hpp"

namespace tb = cubeplan::testbed;
namespace so3 = cubeplan::planner::so3;

namespace {

tb::LedTrialOptions trials(int frames, double range, bool tracking) {
  tb::LedTrialOptions o;
  o.frames = frames;
  o.range = range;
  o.tracking = tracking;
  o.render.centreJitter = 0.3;  // the acceptance set-up's 0.3 px noise on each centre
  return o;
}

void print(const char* what, const tb::LedTrialStats& s) {
  std::printf(
      "%s: %d/%d found, wrong vehicle %d, wrong pose %d, lateral %.3f mm, depth %.3f mm, "
      "rotation %.3f deg, centroid %.4f px (%d), NEES %.2f, within 2x %.3f, median %.2f ms, "
      "p99 %.2f ms\n",
      what, s.found, s.frames, s.wrongVehicle, s.wrongStatus, s.lateralRms * 1e3, s.depthRms * 1e3,
      s.rotationRmsDeg, s.centroidRms, s.centroidSamples, s.meanNees, s.withinTwice,
      tb::quantile(s.frameMs, 0.5), tb::quantile(s.frameMs, 0.99));
}

}  // namespace

// Grunert's P3P on random triples: the true pose is among the solutions (but for
// near-degenerate triples), every solution puts the points on their bearings, and every
// valid solution of OpenCV's AP3P is among ours (but for near-degenerate triples).
TEST(LedP3P, FindsTheTruePoseAndOpenCvsSolutions) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int truthFound = 0, compared = 0, unmatched = 0;
  const int trials = 500;
  for (int trial = 0; trial < trials; ++trial) {
    std::array<Eigen::Vector3d, 3> X;
    for (auto& x : X)
      x = 0.05 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d R = so3::exp(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Vector3d t(0.2 * u(rng), 0.2 * u(rng), 1.0 + 0.5 * u(rng));
    std::array<Eigen::Vector3d, 3> f;
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (std::size_t i = 0; i < 3; ++i) {
      const Eigen::Vector3d p = R * X[i] + t;
      f[i] = p.normalized();
      obj.emplace_back(X[i].x(), X[i].y(), X[i].z());
      img.emplace_back(p.x() / p.z(), p.y() / p.z());
    }
    auto onBearings = [&](const Eigen::Matrix3d& Rs, const Eigen::Vector3d& ts, double tol) {
      for (std::size_t i = 0; i < 3; ++i)
        if ((Rs * X[i] + ts).normalized().cross(f[i]).norm() > tol)
          return false;
      return true;
    };
    std::array<Eigen::Matrix3d, 4> Rs;
    std::array<Eigen::Vector3d, 4> ts;
    const int n = tb::solveP3P(X, f, Rs, ts);
    bool found = false;
    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
      EXPECT_TRUE(onBearings(Rs[k], ts[k], 1e-6)) << "trial " << trial << " solution " << k;
      EXPECT_NEAR((Rs[k].transpose() * Rs[k] - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
      found = found || ((ts[k] - t).norm() < 1e-6 && so3::angleBetween(Rs[k], R) < 1e-6);
    }
    truthFound += found ? 1 : 0;
    std::vector<cv::Mat> rv, tv;
    const int m =
        cv::solveP3P(obj, img, cv::Matx33d::eye(), cv::noArray(), rv, tv, cv::SOLVEPNP_AP3P);
    for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j) {
      cv::Matx33d Rc;
      cv::Rodrigues(rv[j], Rc);
      Eigen::Matrix3d Re;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          Re(r, c) = Rc(r, c);
      const Eigen::Vector3d tc(tv[j].at<double>(0), tv[j].at<double>(1), tv[j].at<double>(2));
      if (!onBearings(Re, tc, 1e-7))
        continue;  // AP3P's own inexact or spurious solutions
      bool matched = false;
      for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k)
        matched = matched || (ts[k] - tc).norm() < 1e-4 * tc.norm();
      unmatched += matched ? 0 : 1;
      ++compared;
    }
  }
  EXPECT_GE(truthFound, trials * 99 / 100);
  EXPECT_GT(compared, trials);
  // Near-degenerate triples (points almost equidistant from the camera) have clusters of
  // nearly equal solutions, where matching one by one is ill-posed.
  EXPECT_LE(unmatched, compared / 100);
}

TEST(LedTracker, AccuracyAtOneMetre) {
  const tb::LedTrialStats s = tb::runLedTrials(trials(300, 1.0, true));
  print("1 m", s);
  EXPECT_EQ(s.found, s.frames);
  EXPECT_EQ(s.wrongStatus, 0);
  EXPECT_LE(s.lateralRms, 0.5e-3);
  EXPECT_LE(s.depthRms, 4e-3);
  EXPECT_LE(s.rotationRmsDeg, 0.5);
}

TEST(LedTracker, AccuracyAtTwoMetres) {
  const tb::LedTrialStats s = tb::runLedTrials(trials(300, 2.0, true), {2e-3, 15e-3, 1.0});
  print("2 m", s);
  EXPECT_GE(s.found, s.frames - 3);
  EXPECT_EQ(s.wrongStatus, 0);
  EXPECT_LE(s.depthRms, 15e-3);
  EXPECT_LE(s.rotationRmsDeg, 1.0);
}

TEST(LedTracker, CentroidError) {
  tb::LedTrialOptions o = trials(100, 1.0, true);
  o.render.centreJitter = 0.0;
  const tb::LedTrialStats s = tb::runLedTrials(o);
  print("centroid", s);
  EXPECT_GT(s.centroidSamples, 1000);
  EXPECT_LE(s.centroidRms, 0.05);
}

TEST(LedTracker, IdentifiesAmongThreePatterns) {
  tb::LedTrialOptions o = trials(150, 1.0, false);
  o.patterns = 3;
  const tb::LedTrialStats s = tb::runLedTrials(o);
  print("identification", s);
  EXPECT_EQ(s.wrongVehicle, 0);
  EXPECT_GE(s.found, s.frames - 1);
  EXPECT_EQ(s.wrongStatus, 0);
}

TEST(LedTracker, ClutterAndOcclusion) {
  tb::LedTrialOptions o = trials(150, 1.0, false);
  o.patterns = 2;
  o.render.spuriousBlobs = 2;
  o.render.randomOccluded = 1;
  const tb::LedTrialStats s = tb::runLedTrials(o);
  print("clutter", s);
  EXPECT_EQ(s.wrongVehicle, 0);
  EXPECT_EQ(s.wrongStatus, 0);
  // The right vehicle in at least 99 % of the frames, its errors within twice the limits.
  EXPECT_GE(s.found, s.frames * 99 / 100);
  EXPECT_LE(s.lateralRms, 2 * 0.5e-3);
  EXPECT_LE(s.depthRms, 2 * 4e-3);
  EXPECT_LE(s.rotationRmsDeg, 2 * 0.5);
}

// The combined per-frame criterion in clutter (right vehicle, lateral ≤ 1 mm, depth ≤ 8 mm,
// rotation ≤ 1°) against its noise floor, the same solver on each frame's true
// correspondences: the tracker stays within 1.5 points of the floor, and an LED matched to
// a spot not its own (two LEDs' spots merged into one) spoils a pose in at most 1 % of the
// frames (4 of these 300 before merged spots were left out of the fit, 1 now).
TEST(LedTracker, ClutterPosesNearTheirNoiseFloor) {
  tb::LedTrialOptions o = trials(300, 1.0, false);
  o.patterns = 2;
  o.render.spuriousBlobs = 2;
  o.render.randomOccluded = 1;
  const tb::LedTrialStats s = tb::runLedTrials(o);
  int spoiled = 0, floorFound = 0;
  for (const tb::LedTrialFrame& f : s.perFrame) {
    floorFound += f.oracle ? 1 : 0;
    if (f.found && !f.within && f.oracleWithin && (f.misassigned > 0 || f.spuriousInliers > 0))
      ++spoiled;
  }
  std::printf("clutter: within 2x %.3f, noise floor %.3f, spoiled by a wrong match %d of %d\n",
              s.withinTwice, s.oracleWithinTwice, spoiled, s.frames);
  ASSERT_EQ(static_cast<int>(s.perFrame.size()), s.frames);
  // The floor exists on (nearly) every frame: 300 of 300 with GCC -O2, 298 of 300 with
  // clang -O1 (the tsan preset), whose rounding changes which spots two frames detect.
  EXPECT_GE(floorFound, s.frames * 99 / 100);
  EXPECT_EQ(s.wrongVehicle, 0);
  EXPECT_GE(s.withinTwice, s.oracleWithinTwice - 0.015);
  EXPECT_LE(spoiled, s.frames / 100);
}

// The tracker's solver on exact correspondences gives the exact pose.
TEST(LedTracker, SolveLedPoseOnExactCorrespondences) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto leds = tb::trialPatterns(1)[0].leds;
  const Eigen::Matrix3d R = so3::exp(Eigen::Vector3d(0.2, -0.3, 0.1));
  const Eigen::Vector3d t(0.05, -0.02, 1.1);
  std::vector<Eigen::Vector2d> px;
  for (const Eigen::Vector3d& p : leds) {
    const Eigen::Vector3d q = camera.K * (R * p + t);
    px.emplace_back(q.x() / q.z(), q.y() / q.z());
  }
  const tb::LedPoseSolution sol = tb::solveLedPose(camera, leds, px);
  ASSERT_TRUE(sol.ok) << sol.reason;
  EXPECT_LT((sol.t - t).norm(), 1e-9);
  EXPECT_LT(so3::log(sol.R * R.transpose()).norm(), 1e-9);
  EXPECT_LT(sol.rmsPx, 1e-6);
  EXPECT_FALSE(tb::solveLedPose(camera, {leds[0], leds[1], leds[2]}, {px[0], px[1], px[2]}).ok);
}

// Every unusable frame gets "no pose" with its reason, and no vehicle is reported.
TEST(LedTracker, BadFramesGiveNoPoseWithTheReason) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(2);
  tb::LedTracker tracker(camera, patterns);
  auto statusOf = [&](const tb::Image& image) {
    const tb::LedTrackResult r = tracker.process(image, 0.0);
    EXPECT_EQ(r.frame.poses.size(), 2u);
    EXPECT_EQ(r.frame.poses[0].status, r.frame.poses[1].status);
    EXPECT_FALSE(r.frame.poses[0].found());
    EXPECT_FALSE(r.frame.poses[0].reason.empty());
    return r.frame.poses[0].status;
  };
  tb::Image black{640, 480, 1, std::vector<std::uint8_t>(640 * 480, 0)};
  EXPECT_EQ(statusOf(black), tb::PoseStatus::BlackImage);
  tb::Image white{640, 480, 1, std::vector<std::uint8_t>(640 * 480, 255)};
  EXPECT_EQ(statusOf(white), tb::PoseStatus::SaturatedImage);
  tb::Image small{320, 240, 1, std::vector<std::uint8_t>(320 * 240, 10)};
  EXPECT_EQ(statusOf(small), tb::PoseStatus::WrongSize);
  EXPECT_EQ(statusOf(tb::Image{}), tb::PoseStatus::WrongSize);
  tb::Image torn{640, 480, 1, std::vector<std::uint8_t>(1000, 10)};
  EXPECT_EQ(statusOf(torn), tb::PoseStatus::WrongSize);
  // A frame of clutter only: no vehicle.
  tb::LedRenderOptions o;
  o.spuriousBlobs = 9;
  tb::CameraPose away;
  away.t = Eigen::Vector3d(0, 0, -1);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    o.seed = seed;
    const auto frame = tb::renderLeds(camera, {patterns[0]}, {away}, o);
    EXPECT_EQ(statusOf(frame.image), tb::PoseStatus::NoVehicle) << "seed " << seed;
  }
  // Too few LEDs: 5 of 8 hidden (3 spots), or 4 hidden (4 spots; a pose needs 5).
  tb::CameraPose front;
  front.t = Eigen::Vector3d(0.02, -0.01, 1.0);
  o.spuriousBlobs = 0;
  o.occluded = {{0, 0}, {0, 2}, {0, 4}, {0, 6}, {0, 7}};
  EXPECT_EQ(statusOf(tb::renderLeds(camera, {patterns[0]}, {front}, o).image),
            tb::PoseStatus::TooFewLeds);
  o.occluded = {{0, 0}, {0, 2}, {0, 4}, {0, 6}};
  const auto four = tracker.process(tb::renderLeds(camera, {patterns[0]}, {front}, o).image, 0.0);
  EXPECT_FALSE(four.frame.poses[0].found());
  EXPECT_EQ(four.frame.poses[0].status, tb::PoseStatus::TooFewLeds) << four.frame.poses[0].reason;
  EXPECT_FALSE(four.frame.poses[1].found());
  // And the same vehicle with every LED is found, then lost in a black frame and found
  // again by the cold start.
  o.occluded.clear();
  const auto image = tb::renderLeds(camera, {patterns[0]}, {front}, o).image;
  EXPECT_TRUE(tracker.process(image, 1.0).frame.poses[0].found());
  EXPECT_EQ(tracker.process(black, 2.0).frame.poses[0].status, tb::PoseStatus::BlackImage);
  const auto again = tracker.process(image, 3.0);
  ASSERT_TRUE(again.frame.poses[0].found());
  EXPECT_FALSE(again.matches[0].tracked);
  EXPECT_NEAR((again.frame.poses[0].t - front.t).norm(), 0.0, 0.01);
  EXPECT_TRUE(tracker.process(image, 4.0).matches[0].tracked);
}

// Clutter alone, many frames: never a pose (no confident wrong pose).
TEST(LedTracker, NeverAPoseFromClutter) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(3);
  tb::LedTracker tracker(camera, patterns);
  tb::LedRenderOptions o;
  tb::CameraPose away;
  away.t = Eigen::Vector3d(0, 0, -1);
  int poses = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    o.seed = seed;
    o.spuriousBlobs = 4 + static_cast<int>(seed % 9);
    const auto r = tracker.process(tb::renderLeds(camera, {patterns[0]}, {away}, o).image, 0.0);
    for (const auto& e : r.frame.poses)
      poses += e.found() ? 1 : 0;
  }
  EXPECT_EQ(poses, 0);
}

// The pose source interface: a provider of frames feeds next() until it ends.
TEST(LedTracker, IsAPoseSource) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(2);
  int k = 0;
  tb::LedTracker tracker(
      camera, patterns, {}, [&](std::stop_token) -> std::optional<tb::TimedImage> {
        if (k == 3)
          return std::nullopt;
        tb::CameraPose p;
        p.t = Eigen::Vector3d(0.01 * k, 0, 1.2);
        tb::LedRenderOptions o;
        o.seed = static_cast<std::uint64_t>(k + 1);
        return tb::TimedImage{tb::renderLeds(camera, {patterns[1]}, {p}, o).image, 0.1 * k++};
      });
  tb::PoseSource& source = tracker;
  EXPECT_EQ(source.vehicles(), (std::vector<std::string>{"chaser", "target"}));
  std::stop_source stop;
  int frames = 0;
  while (auto f = source.next(stop.get_token())) {
    ASSERT_EQ(f->poses.size(), 2u);
    EXPECT_FALSE(f->poses[0].found());
    EXPECT_TRUE(f->poses[1].found()) << f->poses[1].reason;
    EXPECT_NEAR(f->poses[1].t.x(), 0.01 * frames, 1e-3);
    EXPECT_DOUBLE_EQ(f->time, 0.1 * frames);
    ++frames;
  }
  EXPECT_EQ(frames, 3);
  stop.request_stop();
  EXPECT_FALSE(source.next(stop.get_token()));
}
