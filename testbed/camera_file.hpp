#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "testbed/camera.hpp"

/// Camera files: the calibration writes a CameraModel in two formats, and every consumer
/// (LED pose estimation, simulator, `cubeplan-cli vpe --camera`) reads either back.
///
/// - OpenCV FileStorage YAML, the fields OpenCV's calibration sample writes
///   (calibration_time, nframes, image_width, image_height, board_width, board_height,
///   square_size, [aspectRatio], flags, camera_matrix, distortion_coefficients,
///   avg_reprojection_error, per_view_reprojection_errors, extrinsic_parameters).
/// - ROS camera_info YAML, fields in the order ROS writes them: image_width,
///   image_height, camera_name, camera_matrix, distortion_model, distortion_coefficients,
///   rectification_matrix, projection_matrix.
///
/// Numbers are written with 17 significant digits, so K and D read back exactly (to the
/// last bit) from either format. Both writers are atomic: a reader sees the old file or
/// the new one. Thread safety: the functions share no state; call them from any thread.
namespace cubeplan::testbed {

/// A camera file could not be read or written. what() starts with the file's path and
/// names the offending field, e.g. "cam.yml: camera_matrix: fx must be positive".
class CameraFileError : public Error {
 public:
  CameraFileError(const std::string& path, const std::string& problem) : Error(path, "", problem) {}
  const std::string& path() const noexcept { return file(); }
};

/// What a calibration adds to the OpenCV file beyond the camera itself (all optional:
/// an empty record writes nframes 0 and no per-view fields).
struct CalibrationRecord {
  std::string calibrationTime;  ///< written as given; empty: the current local time
  int boardWidth = 0;           ///< inner corners (chessboard) or circles per row
  int boardHeight = 0;
  double squareSize = 0.0;   ///< m, the board's square (or circle) spacing
  double aspectRatio = 0.0;  ///< fx/fy, written when the fix-aspect-ratio flag is set
  /// OpenCV's calibrateCamera flag bits as the file stores them (0: OpenCV's default).
  int flags = 0;
  double rms = 0.0;                ///< avg_reprojection_error, px
  std::vector<double> perViewRms;  ///< px, one per view
  /// One row per view: rotation vector (3) then translation (3, m), board to camera.
  std::vector<std::array<double, 6>> extrinsics;
};

/// Which format a camera file was in.
enum class CameraFileFormat { OpenCv, Ros };

/// Writes the OpenCV FileStorage YAML file (see above). Throws CameraFileError for an
/// invalid camera (size, K, D: the field is named) or a file that cannot be written.
void writeOpenCvCameraFile(const std::string& path, const CameraModel& camera,
                           const CalibrationRecord& record = {});

/// Writes the ROS camera_info YAML file. distortion_model is plumb_bob for up to 5
/// coefficients (fewer are padded with zeros to 5) and rational_polynomial for up to 8
/// (padded to 8); more coefficients than 8 cannot be written in this format.
/// projection_matrix is [K' | 0] with K' OpenCV's optimal new camera matrix for alpha 0,
/// as ROS's calibrator writes it; rectification_matrix is the identity (monocular).
void writeRosCameraInfo(const std::string& path, const CameraModel& camera);

/// Reads a camera file in either format (recognised by its content, not its name) and
/// checks it: a positive image size, K = [fx 0 cx; 0 fy cy; 0 0 1] (skew allowed) with
/// finite fx, fy > 0, 0, 4, 5, 8, 12 or 14 finite distortion coefficients. Trailing zero
/// coefficients written by the padding above are kept as they are. `format`, when
/// given, receives the format found. Throws CameraFileError naming the file and field.
CameraModel readCameraFile(const std::string& path, CameraFileFormat* format = nullptr);

/// The same from the file's text; `path` names it in messages.
CameraModel parseCameraFile(std::string text, const std::string& path,
                            CameraFileFormat* format = nullptr);

/// Checks a camera as readCameraFile does; throws std::invalid_argument naming the field
/// (image_width, image_height, camera_matrix, distortion_coefficients).
void validateCamera(const CameraModel& camera);

}  // namespace cubeplan::testbed
