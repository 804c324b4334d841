#pragma once

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "testbed/camera.hpp"
#include "testbed/camera_file.hpp"
#include "testbed/image.hpp"

/// Camera calibration from views of a planar board, step by step as OpenCV's calibration
/// sample does it, with the quality rules of the two tools people calibrate with:
///
/// 1. Detect the board in each image (detectBoard): a chessboard's inner corners with
///    findChessboardCorners (adaptive threshold, normalised image, fast check) refined by
///    cornerSubPix (11 × 11 window, 30 iterations or 0.1 px), or the centres of OpenCV's
///    asymmetric circles grid with findCirclesGrid.
/// 2. Calibrate (calibrate): calibrateCameraExtended over all views with the user's flags
///    (OpenCV's default, 0, unless set), giving K, D, the RMS reprojection error over all
///    corners, the RMS of each view, each view's board pose and the standard deviations of
///    the intrinsics, reported as 95 % intervals (1.96 σ).
/// 3. Judge the views: ROS camera_calibration's per-view parameters (X, Y, Size, Skew),
///    its keep rule (a view is kept only when the L1 distance of its parameters to every
///    kept view is above 0.2) and its four progress bars; the 10 × 10 coverage grid of
///    OpenCV's interactive-calibration; and a verdict by each tool's rules, stated plainly.
///
/// Every function is pure (no shared state, no output) and may run on any thread.
namespace cubeplan::testbed {

/// Bad input to the calibration (a board, a flag name, too few views); what() names it.
struct CalibrationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class BoardKind {
  Chessboard,        ///< width × height inner corners, `spacing` the square's side
  AsymmetricCircles  ///< OpenCV's asymmetric grid: width circles per row, height rows
};

/// A planar calibration target. Object points are in the board's plane z = 0, in
/// metres: a chessboard's corner (j, i) at (j·s, i·s); an asymmetric grid's circle
/// (j, i) at ((2j + i mod 2)·s, i·s), as OpenCV's sample and findCirclesGrid order them.
struct Board {
  BoardKind kind = BoardKind::Chessboard;
  int width = 9;
  int height = 6;
  double spacing = 0.025;  ///< m

  int points() const { return width * height; }
  std::vector<Eigen::Vector3d> objectPoints() const;
};

/// Parses "9x6" (inner corners, or circles per row × rows) into `board`'s size; throws
/// CalibrationError naming the text when it is not two integers ≥ 2 (a chessboard also
/// needs ≥ 3 in one direction, as findChessboardCorners does).
void parseBoardSize(const std::string& text, Board& board);
/// Throws CalibrationError when the board cannot be used (size, spacing > 0, finite).
void validateBoard(const Board& board);

/// Options of calibrateCameraExtended a user can set; all off is OpenCV's default.
struct CalibrationFlags {
  bool fixAspectRatio = false;  ///< keep fx/fy = aspectRatio
  double aspectRatio = 1.0;
  bool zeroTangential = false;  ///< p1 = p2 = 0
  bool fixK3 = false;           ///< k3 = 0
  bool rationalModel = false;   ///< k4, k5, k6 as well (8 coefficients)

  /// The same flags as OpenCV's bit mask (what the OpenCV camera file stores as flags).
  int openCvBits() const;
  /// "fix-aspect-ratio,zero-tangential" (empty for none), the names parseFlags reads.
  std::string names() const;
};
/// Parses comma-separated names: fix-aspect-ratio, zero-tangential, fix-k3,
/// rational-model ("" or "none" for none); throws CalibrationError naming an unknown one.
CalibrationFlags parseFlags(const std::string& text);

/// A board found in one image: its points in board order, in pixels.
struct Detection {
  bool found = false;
  int imageWidth = 0;
  int imageHeight = 0;
  std::vector<Eigen::Vector2d> points;
};

/// Finds `board` in `image` (grey or colour) as described above; found = false when the
/// board is not there (or not all of it). Throws CalibrationError for an empty image.
Detection detectBoard(const Image& image, const Board& board);

/// ROS camera_calibration's description of one view, each in [0, 1]: X and Y the mean
/// point position (the image shrunk by half the board's apparent size on each side),
/// Size √(board area / image area), Skew 2·|90° − the angle at the board's top-right
/// outer corner| in radians, capped at 1.
struct ViewMetrics {
  double x = 0.0, y = 0.0, size = 0.0, skew = 0.0;
  std::array<double, 4> asArray() const { return {x, y, size, skew}; }
};
ViewMetrics viewMetrics(const Detection& detection, const Board& board);
/// L1 distance of (X, Y, Size, Skew).
double metricsDistance(const ViewMetrics& a, const ViewMetrics& b);
/// ROS's keep rule: true when `candidate` is more than `threshold` (0.2) from every view
/// in `kept` (true for the first view).
bool isNovelView(const ViewMetrics& candidate, const std::vector<ViewMetrics>& kept,
                 double threshold = 0.2);

/// ROS's progress over a set of views, taken in order through the keep rule.
struct RosProgress {
  std::vector<bool> kept;  ///< per input view: kept by the rule
  int keptCount = 0;
  std::array<double, 4> bars{};  ///< X, Y, Size, Skew: min(range / [0.7, 0.7, 0.4, 0.5], 1)
  bool enough = false;           ///< ≥ 40 kept views or every bar full
};
RosProgress rosProgress(const std::vector<ViewMetrics>& views);
inline constexpr std::array<const char*, 4> kRosBarNames = {"X", "Y", "Size", "Skew"};

/// interactive-calibration's coverage: every point of every view counted in a 10 × 10
/// grid of cells (cell width = image width / 10, integer pixels); quality = mean / σ of
/// the counts (> 1.8 is "covered").
struct Coverage {
  static constexpr int kGrid = 10;
  std::array<int, kGrid * kGrid> counts{};  ///< [row · 10 + column]
  double quality = 0.0;
};
Coverage coverage(const std::vector<Detection>& views);

/// A value with its 95 % interval (± halfWidth = 1.96 σ); halfWidth 0 for a fixed one.
struct Estimate {
  double value = 0.0;
  double halfWidth = 0.0;
};

struct CalibrationResult {
  CameraModel camera;
  CalibrationFlags flags;
  Board board;
  double rms = 0.0;                               ///< px, over all points of all views
  std::vector<double> perViewRms;                 ///< px
  std::vector<std::array<double, 6>> extrinsics;  ///< per view: rvec, tvec (m)
  Estimate fx, fy, cx, cy;
  std::vector<Estimate> distortion;  ///< k1 k2 p1 p2 k3 [k4 k5 k6]
  /// ROS camera_calibration's linearity error of each view and over all views, px (see
  /// linearityError): how straight the board's lines are once undistorted by `camera`.
  std::vector<double> perViewLinearity;
  double linearity = 0.0;
  std::size_t worstView() const;  ///< index of the largest per-view RMS
  /// What writeOpenCvCameraFile stores beside the camera.
  CalibrationRecord record() const;
};

/// Calibrates from ≥ 3 detected views of one image size (the views' order is kept in
/// perViewRms and extrinsics). Throws CalibrationError naming the problem: too few
/// views, a view without the board, views of different sizes, or a calibration that
/// does not converge to finite values.
CalibrationResult calibrate(const std::vector<Detection>& views, const Board& board,
                            const CalibrationFlags& flags = {});

/// The linearity error of ROS camera_calibration: each view's points are undistorted with
/// `camera` (cv::undistortPoints into the pinhole image of the same K, px), a straight line
/// is fitted (total least squares, cv::fitLine) through every row and every column of the
/// board that holds at least 3 points (rows and columns of the board's object points: a
/// chessboard's rows and columns, an asymmetric grid's rows and its columns of one
/// parity), and the error is the RMS distance of the points from their lines. ROS checks
/// the rows only, each against the line through its two end points; fitting both
/// directions uses every point and does not depend on the end points' noise. A straight
/// board seen through a well-calibrated camera has near zero linearity error (noise only,
/// tenths of a pixel); a wrong distortion model bends the lines and raises it.
struct Linearity {
  std::vector<double> perView;  ///< px, one per view (0 for a view without the board)
  double overall = 0.0;         ///< px, RMS over every point of every view
};
Linearity linearityError(const std::vector<Detection>& views, const Board& board,
                         const CameraModel& camera);

/// OpenCV interactive-calibration's frame rule: at most kInteractiveMaxFrames views are
/// kept; above it the view with the largest α · RMS_i + (1 − α) · (Q_−i − Q) is dropped
/// (α = 0.1, its filterAlpha; RMS_i the view's reprojection error, px; Q the coverage
/// quality of all views and Q_−i that without view i: a view whose removal makes the
/// coverage more even, or that fits badly, goes first). Returns the index of that view in
/// `views` (as calibrated in `result`, same order). Throws CalibrationError when the
/// sizes differ or there are no views.
inline constexpr int kInteractiveMaxFrames = 30;
inline constexpr double kInteractiveFilterAlpha = 0.1;
std::size_t interactiveWorstView(const CalibrationResult& result,
                                 const std::vector<Detection>& views,
                                 double alpha = kInteractiveFilterAlpha);

/// A verdict by one tool's rules: `enough` and one plain sentence per rule, each saying
/// what was measured, what the rule needs and whether it is met.
struct Verdict {
  bool enough = false;
  std::vector<std::string> checks;
  std::string summary;  ///< e.g. "NOT enough by OpenCV interactive-calibration's rules: …"
};
/// OpenCV interactive-calibration: more than 10 views; 1.96 σ/f and 1.96 σ/c below 5 %
/// for fx, fy, cx, cy; σ/|k| ≤ 1 for k1, k2, p1, p2, k3; RMS below 0.5 px; coverage
/// quality above 1.8.
Verdict interactiveCalibrationVerdict(const CalibrationResult& result, const Coverage& coverage);
/// ROS camera_calibration: CALIBRATE is offered at ≥ 40 kept views or when all four bars
/// are full.
Verdict rosVerdict(const RosProgress& progress);

/// `image` undistorted with `camera` (OpenCV's optimal new camera matrix, alpha 0: only
/// valid pixels, as interactive-calibration shows it). Same size and channels.
Image undistort(const Image& image, const CameraModel& camera);

}  // namespace cubeplan::testbed
