#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "testbed/camera.hpp"
#include "testbed/image.hpp"
#include "testbed/led_pattern.hpp"

/// A synthetic camera frame of the vehicles' LEDs, for the tests, the benchmarks and the
/// air-table simulator: each visible LED is projected through the calibrated camera (with
/// its distortion, cv::projectPoints) and drawn as a Gaussian spot integrated over each
/// pixel's area, over a flat background with Gaussian pixel noise, clipped to 0..255.
namespace cubeplan::testbed {

/// A vehicle's pose in the camera frame: p_cam = R p_body + t (OpenCV camera axes).
struct CameraPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d(0.0, 0.0, 1.0);  ///< m
};

struct LedRenderOptions {
  double background = 12.0;  ///< DN, the level of the dark background
  double pixelNoise = 2.0;   ///< DN, standard deviation of the Gaussian noise of each pixel
  double spotSigma = 1.2;    ///< px, standard deviation of an LED's Gaussian spot
  /// DN, the spot's peak above the background before clipping; above 255 − background
  /// the spot's core saturates (flat-topped at 255), as an over-exposed LED does.
  double spotPeak = 180.0;
  /// px, standard deviation of a random offset of each drawn spot from the LED's exact
  /// projection (what the LED's shape, the optics and the air do to the centre); the
  /// ground truth keeps both the projection and the drawn centre.
  double centreJitter = 0.0;
  int spuriousBlobs = 0;  ///< extra spots (reflections, other lights) at random places
  /// Occluded LEDs: (vehicle index, LED index) pairs not drawn.
  std::vector<std::pair<int, int>> occluded;
  int randomOccluded = 0;  ///< per vehicle, this many more LEDs (chosen at random) hidden
  std::uint64_t seed = 1;  ///< the same seed and inputs give the same image, bit for bit
};

/// Where each LED went.
struct RenderedLed {
  int vehicle = 0;
  int led = 0;
  Eigen::Vector2d projected = Eigen::Vector2d::Zero();  ///< exact projection, px
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();     ///< the drawn spot's centre, px
  bool inFront = false;                                 ///< in front of the camera (z > 0)
  bool visible = false;  ///< drawn: in front, inside the image and not occluded
  bool occluded = false;
};

struct LedRendering {
  Image image;                            ///< grey, the camera's size
  std::vector<RenderedLed> leds;          ///< every LED of every vehicle, in order
  std::vector<Eigen::Vector2d> spurious;  ///< centres of the spurious blobs, px
};

/// Renders the LEDs of `vehicles` at `poses` (one per vehicle; same size) as `camera`
/// sees them. Pure: no state, safe to call from several threads at once. Throws
/// std::invalid_argument for a camera without a size or mismatched vehicles and poses.
LedRendering renderLeds(const CameraModel& camera, const std::vector<LedVehicle>& vehicles,
                        const std::vector<CameraPose>& poses, const LedRenderOptions& options);

/// Projects body-frame points at `pose` through `camera` (cv::projectPoints with the
/// camera's distortion), px; points behind the camera get NaN.
std::vector<Eigen::Vector2d> projectLeds(const CameraModel& camera,
                                         const std::vector<Eigen::Vector3d>& points,
                                         const CameraPose& pose);

}  // namespace cubeplan::testbed
