#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

/// A calibrated pinhole camera with OpenCV's distortion model, as the calibration writes
/// it and the LED pose estimation and the simulator's renderer use it. Axes are OpenCV's
/// (x right, y down, z forward); a point p_cam projects to pixel coordinates (u, v) with
/// (0, 0) at the centre of the top-left pixel.
namespace cubeplan::testbed {

struct CameraModel {
  int width = 0;  ///< image size, px
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< [fx 0 cx; 0 fy cy; 0 0 1]
  /// OpenCV's order: k1 k2 p1 p2 [k3 [k4 k5 k6]]; empty: no distortion.
  std::vector<double> distortion;
  std::string name = "camera";  ///< camera_name in the ROS file
};

}  // namespace cubeplan::testbed
