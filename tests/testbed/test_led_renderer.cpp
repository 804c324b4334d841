// The synthetic LED frames: reproducible, where OpenCV projects, occlusion and saturation.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/calib3d.hpp>

#include "planner/so3.hpp"
#include "testbed/led_renderer.hpp"
#include "testbed/led_trials.hpp"

namespace tb = cubeplan::testbed;

namespace {

tb::CameraPose pose() {
  tb::CameraPose p;
  p.R = cubeplan::planner::so3::exp(Eigen::Vector3d(0.2, -0.3, 0.1));
  p.t = Eigen::Vector3d(0.15, -0.1, 0.9);
  return p;
}

}  // namespace

TEST(LedRenderer, SameSeedSameImageOtherSeedOther) {
  const auto camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(1);
  tb::LedRenderOptions o;
  o.spuriousBlobs = 2;
  o.centreJitter = 0.3;
  o.seed = 42;
  const auto a = tb::renderLeds(camera, patterns, {pose()}, o);
  const auto b = tb::renderLeds(camera, patterns, {pose()}, o);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  o.seed = 43;
  const auto c = tb::renderLeds(camera, patterns, {pose()}, o);
  EXPECT_NE(a.image.pixels, c.image.pixels);
  EXPECT_EQ(a.image.width, 640);
  EXPECT_EQ(a.image.height, 480);
  EXPECT_EQ(a.spurious.size(), 2u);
}

TEST(LedRenderer, SpotsWhereOpenCvProjectsThem) {
  const auto camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(1);
  const tb::CameraPose p = pose();
  tb::LedRenderOptions o;
  o.pixelNoise = 0.0;
  const auto r = tb::renderLeds(camera, patterns, {p}, o);
  std::vector<cv::Point3d> obj;
  for (const auto& x : patterns[0].leds) {
    const Eigen::Vector3d q = p.R * x + p.t;
    obj.emplace_back(q.x(), q.y(), q.z());
  }
  std::vector<cv::Point2d> img;
  const cv::Matx33d K(600, 0, 319.5, 0, 600, 239.5, 0, 0, 1);
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, camera.distortion, img);
  ASSERT_EQ(r.leds.size(), img.size());
  for (std::size_t i = 0; i < img.size(); ++i) {
    EXPECT_TRUE(r.leds[i].visible);
    EXPECT_NEAR(r.leds[i].centre.x(), img[i].x, 1e-9);
    EXPECT_NEAR(r.leds[i].centre.y(), img[i].y, 1e-9);
    // The brightest pixel of the spot is the one under the centre (no noise).
    const int x = static_cast<int>(std::lround(img[i].x));
    const int y = static_cast<int>(std::lround(img[i].y));
    EXPECT_GE(r.image.at(x, y), 12 + 180 * 0.5);
  }
}

TEST(LedRenderer, OccludedLedsAreNotDrawnAndBrightSpotsSaturate) {
  const auto camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(1);
  tb::LedRenderOptions o;
  o.pixelNoise = 0.0;
  o.occluded = {{0, 2}};
  o.spotPeak = 1000.0;
  const auto r = tb::renderLeds(camera, patterns, {pose()}, o);
  EXPECT_FALSE(r.leds[2].visible);
  EXPECT_TRUE(r.leds[2].occluded);
  const Eigen::Vector2d c = r.leds[2].centre;
  EXPECT_LE(r.image.at(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y()))),
            40);
  const Eigen::Vector2d d = r.leds[3].centre;
  EXPECT_EQ(r.image.at(static_cast<int>(std::lround(d.x())), static_cast<int>(std::lround(d.y()))),
            255);
  // A vehicle behind the camera draws nothing.
  tb::CameraPose behind;
  behind.t = Eigen::Vector3d(0, 0, -1);
  const auto e = tb::renderLeds(camera, patterns, {behind}, o);
  EXPECT_TRUE(std::none_of(e.leds.begin(), e.leds.end(), [](const auto& l) { return l.visible; }));
  EXPECT_EQ(*std::max_element(e.image.pixels.begin(), e.image.pixels.end()), 12);
}
