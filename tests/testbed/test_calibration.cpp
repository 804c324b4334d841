#include "testbed/calibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <array>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "testbed/camera_file.hpp"

namespace tb = cubeplan::testbed;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CUBEPLAN_TEST_DATA) + "/calib";
const char* kNames[] = {"left01", "left02", "left03", "left04", "left05", "left06", "left07",
                        "left08", "left09", "left11", "left12", "left13", "left14"};

tb::Board board() {
  return tb::Board{tb::BoardKind::Chessboard, 9, 6, 0.025};
}

// The 13 views, detected once per test binary.
const std::vector<tb::Detection>& views() {
  static const std::vector<tb::Detection> v = [] {
    std::vector<tb::Detection> d;
    for (const char* n : kNames)
      d.push_back(tb::detectBoard(tb::readImage(kData + "/" + n + ".jpg"), board()));
    return d;
  }();
  return v;
}

const tb::CalibrationResult& defaultResult() {
  static const tb::CalibrationResult r = tb::calibrate(views(), board());
  return r;
}

const tb::CalibrationResult& aspectResult() {
  static const tb::CalibrationResult r = [] {
    tb::CalibrationFlags f;
    f.fixAspectRatio = true;
    return tb::calibrate(views(), board(), f);
  }();
  return r;
}

const tb::CameraModel& reference() {
  static const tb::CameraModel c = tb::readCameraFile(kData + "/left_intrinsics.yml");
  return c;
}

// A complete 9x6 detection on a 640x480 image (a fronto-parallel grid).
tb::Detection synthetic() {
  tb::Detection d;
  d.found = true;
  d.imageWidth = 640;
  d.imageHeight = 480;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 9; ++j)
      d.points.emplace_back(100.0 + 40.0 * j, 100.0 + 40.0 * i);
  return d;
}

}  // namespace

static void checkFindsTheBoardInEveryView() {
  ASSERT_EQ(views().size(), 13u);
  for (std::size_t i = 0; i < views().size(); ++i) {
    EXPECT_TRUE(views()[i].found) << kNames[i];
    EXPECT_EQ(views()[i].points.size(), 54u) << kNames[i];
    EXPECT_EQ(views()[i].imageWidth, 640);
  }
}

// Flags 0: the RMS is OpenCV's own calibrateCamera's on the same corners, and the
// intrinsics agree with OpenCV's reference file to 0.5 %.
static void checkDefaultFlagsMatchOpenCv() {
  const tb::CalibrationResult& r = defaultResult();
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<cv::Point3f> o;
  for (const auto& p : board().objectPoints())
    o.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  for (const auto& v : views()) {
    std::vector<cv::Point2f> pts;
    for (const auto& p : v.points)
      pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    img.push_back(pts);
    obj.push_back(o);
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  const double rms = cv::calibrateCamera(obj, img, cv::Size(640, 480), K, D, rv, tv);
  EXPECT_NEAR(r.rms, rms, 0.01);
  const Eigen::Matrix3d& ref = reference().K;
  EXPECT_NEAR(r.fx.value, ref(0, 0), 0.005 * ref(0, 0));
  EXPECT_NEAR(r.fy.value, ref(1, 1), 0.005 * ref(1, 1));
  EXPECT_NEAR(r.cx.value, ref(0, 2), 0.005 * ref(0, 2));
  EXPECT_NEAR(r.cy.value, ref(1, 2), 0.005 * ref(1, 2));
  EXPECT_EQ(r.camera.distortion.size(), 5u);
  EXPECT_EQ(r.perViewRms.size(), 13u);
  EXPECT_EQ(r.extrinsics.size(), 13u);
  // The intervals are real: positive and narrower than the value.
  EXPECT_GT(r.fx.halfWidth, 0.0);
  EXPECT_LT(r.fx.halfWidth, 0.05 * r.fx.value);
  std::printf("flags 0: RMS %.4f px (OpenCV %.4f), fx %.3f fy %.3f cx %.3f cy %.3f\n", r.rms, rms,
              r.fx.value, r.fy.value, r.cx.value, r.cy.value);
}

// With fix-aspect-ratio and the sample's corner refinement: OpenCV's reference RMS
// (0.3926 px) and left02 the worst view, as the reference file records.
static void checkFixAspectRatioReproducesTheSample() {
  const tb::CalibrationResult& r = aspectResult();
  EXPECT_NEAR(r.rms, 0.393, 0.02);
  EXPECT_DOUBLE_EQ(r.fx.value, r.fy.value);
  EXPECT_EQ(std::string(kNames[r.worstView()]), "left02");
  EXPECT_NEAR(r.perViewRms[1], 1.182, 0.1);
  const Eigen::Matrix3d& ref = reference().K;
  EXPECT_NEAR(r.fx.value, ref(0, 0), 0.005 * ref(0, 0));
  std::printf("fix-aspect-ratio: RMS %.4f px, f %.3f cx %.3f cy %.3f, left02 %.3f px\n", r.rms,
              r.fx.value, r.cx.value, r.cy.value, r.perViewRms[1]);
}

// Neither tool's rules call the 13 views enough, and the verdicts say so.
static void checkSampleSetIsNotEnoughByEitherTool() {
  const tb::CalibrationResult& r = aspectResult();
  const tb::Coverage c = tb::coverage(views());
  const tb::Verdict ic = tb::interactiveCalibrationVerdict(r, c);
  EXPECT_FALSE(ic.enough);
  EXPECT_NE(ic.summary.find("NOT enough by OpenCV interactive-calibration"), std::string::npos);
  EXPECT_NE(ic.summary.find("coverage"), std::string::npos) << ic.summary;
  std::vector<tb::ViewMetrics> m;
  for (const auto& v : views())
    m.push_back(tb::viewMetrics(v, board()));
  const tb::RosProgress p = tb::rosProgress(m);
  const tb::Verdict ros = tb::rosVerdict(p);
  EXPECT_FALSE(ros.enough);
  EXPECT_NE(ros.summary.find("NOT enough by ROS"), std::string::npos);
  EXPECT_LT(p.keptCount, 40);
  std::printf("%s\n%s\ncoverage %.3f, ROS kept %d, bars %.2f %.2f %.2f %.2f\n", ic.summary.c_str(),
              ros.summary.c_str(), c.quality, p.keptCount, p.bars[0], p.bars[1], p.bars[2],
              p.bars[3]);
}

// Dropping the worst view and recalibrating lowers the RMS.
static void checkDroppingTheWorstViewLowersRms() {
  const tb::CalibrationResult& r = aspectResult();
  std::vector<tb::Detection> rest = views();
  rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(r.worstView()));
  tb::CalibrationFlags f;
  f.fixAspectRatio = true;
  const tb::CalibrationResult r2 = tb::calibrate(rest, board(), f);
  EXPECT_EQ(r2.perViewRms.size(), 12u);
  EXPECT_LT(r2.rms, r.rms - 0.05);
}

// The camera written by a calibration reads back from both files.
static void checkResultRoundTripsThroughBothFiles() {
  const tb::CalibrationResult& r = defaultResult();
  const fs::path dir = fs::temp_directory_path() / "cubeplan-calibration-roundtrip";
  fs::create_directories(dir);
  tb::writeOpenCvCameraFile((dir / "camera.yml").string(), r.camera, r.record());
  tb::writeRosCameraInfo((dir / "camera_info.yaml").string(), r.camera);
  for (const char* f : {"camera.yml", "camera_info.yaml"}) {
    const tb::CameraModel c = tb::readCameraFile((dir / f).string());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(c.K(i, j), r.camera.K(i, j), 1e-12 * std::max(1.0, std::abs(r.camera.K(i, j))));
    ASSERT_EQ(c.distortion.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i)
      EXPECT_NEAR(c.distortion[i], r.camera.distortion[i],
                  1e-12 * std::abs(r.camera.distortion[i]));
  }
  fs::remove_all(dir);
}

// The acceptance checks on the 13 views, in one test so that the board is detected and the
// camera calibrated once (each ctest case is a process of its own).
TEST(Calibration, AcceptanceOnOpenCvSampleViews) {
  for (const auto& [name, check] : std::initializer_list<std::pair<const char*, void (*)()>>{
           {"finds the board in every view", checkFindsTheBoardInEveryView},
           {"flags 0 match OpenCV", checkDefaultFlagsMatchOpenCv},
           {"fix-aspect-ratio reproduces the sample", checkFixAspectRatioReproducesTheSample},
           {"not enough by either tool", checkSampleSetIsNotEnoughByEitherTool},
           {"dropping the worst view", checkDroppingTheWorstViewLowersRms},
           {"both files round trip", checkResultRoundTripsThroughBothFiles}}) {
    SCOPED_TRACE(name);
    check();
  }
}

TEST(Calibration, RosMetricsAndKeepRule) {
  // A board filling the middle of the image, square to the camera: X = Y = 0.5, no skew.
  tb::Board b{tb::BoardKind::Chessboard, 3, 3, 0.01};
  tb::Detection d;
  d.found = true;
  d.imageWidth = 400;
  d.imageHeight = 400;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      d.points.emplace_back(150.0 + 50.0 * j, 150.0 + 50.0 * i);
  const tb::ViewMetrics m = tb::viewMetrics(d, b);
  EXPECT_NEAR(m.x, 0.5, 1e-12);
  EXPECT_NEAR(m.y, 0.5, 1e-12);
  EXPECT_NEAR(m.size, 0.25, 1e-12);  // √(100² / 400²)
  EXPECT_NEAR(m.skew, 0.0, 1e-12);
  tb::ViewMetrics near = m, far = m;
  near.x += 0.1;
  near.y += 0.1;  // L1 0.2: not above the threshold
  far.x += 0.21;
  EXPECT_FALSE(tb::isNovelView(near, {m}));
  EXPECT_TRUE(tb::isNovelView(far, {m}));
  const tb::RosProgress p = tb::rosProgress({m, near, far});
  EXPECT_EQ(p.keptCount, 2);
  EXPECT_NEAR(p.bars[0], 0.21 / 0.7, 1e-12);
  EXPECT_NEAR(p.bars[2], 0.25 / 0.4, 1e-12);
}

TEST(Calibration, BadInputNamesTheProblem) {
  tb::Board b;
  EXPECT_THROW(tb::parseBoardSize("9by6", b), tb::CalibrationError);
  EXPECT_THROW(tb::parseBoardSize("1x6", b), tb::CalibrationError);
  EXPECT_THROW(tb::parseBoardSize("x6", b), tb::CalibrationError);
  tb::parseBoardSize("7x5", b);
  EXPECT_EQ(b.width, 7);
  EXPECT_EQ(b.height, 5);
  try {
    tb::parseFlags("fix-aspect-ratio,fix-k9");
    ADD_FAILURE();
  } catch (const tb::CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("'fix-k9'"), std::string::npos);
  }
  const tb::CalibrationFlags f = tb::parseFlags("zero-tangential,rational-model");
  EXPECT_EQ(f.names(), "zero-tangential,rational-model");
  EXPECT_THROW(tb::calibrate({synthetic(), synthetic()}, board()), tb::CalibrationError);
  tb::Detection missing;
  EXPECT_THROW(tb::calibrate({synthetic(), synthetic(), missing}, board()), tb::CalibrationError);
}

// The asymmetric circles grid: its object points follow OpenCV's layout.
TEST(Calibration, AsymmetricGridLayout) {
  tb::Board b{tb::BoardKind::AsymmetricCircles, 4, 11, 0.02};
  const auto p = b.objectPoints();
  ASSERT_EQ(p.size(), 44u);
  EXPECT_DOUBLE_EQ(p[1].x(), 0.04);
  EXPECT_DOUBLE_EQ(p[4].x(), 0.02);
  EXPECT_DOUBLE_EQ(p[4].y(), 0.02);
}

TEST(Calibration, UndistortKeepsSize) {
  const tb::Image img = tb::readImage(kData + "/left01.jpg");
  const tb::Image u = tb::undistort(img, reference());
  EXPECT_EQ(u.width, img.width);
  EXPECT_EQ(u.height, img.height);
  EXPECT_NE(u.pixels, img.pixels);
}

// An asymmetric circles grid drawn on an image is found, in OpenCV's order, and its
// points follow the board's layout (one scale, one offset).
TEST(Calibration, DetectsAnAsymmetricCirclesGrid) {
  const tb::Board b{tb::BoardKind::AsymmetricCircles, 4, 11, 0.02};
  cv::Mat img(480, 640, CV_8UC1, cv::Scalar(255));
  const double scale = 1000.0;  // px per m
  const cv::Point2d origin(150.0, 40.0);
  for (const auto& p : b.objectPoints())
    cv::circle(img,
               cv::Point(static_cast<int>(origin.x + scale * p.x()),
                         static_cast<int>(origin.y + scale * p.y())),
               7, cv::Scalar(0), cv::FILLED, cv::LINE_AA);
  tb::Image image;
  image.width = img.cols;
  image.height = img.rows;
  image.pixels.assign(img.datastart, img.dataend);
  const tb::Detection d = tb::detectBoard(image, b);
  ASSERT_TRUE(d.found);
  ASSERT_EQ(d.points.size(), 44u);
  // Every detected point is the image of some object point, one to one.
  std::vector<bool> used(44, false);
  for (const auto& q : d.points) {
    int best = -1;
    double bestDist = 1e9;
    const auto obj = b.objectPoints();
    for (std::size_t k = 0; k < obj.size(); ++k) {
      const double dist = std::hypot(q.x() - (origin.x + scale * obj[k].x()),
                                     q.y() - (origin.y + scale * obj[k].y()));
      if (dist < bestDist) {
        bestDist = dist;
        best = static_cast<int>(k);
      }
    }
    EXPECT_LT(bestDist, 1.0);
    EXPECT_FALSE(used[static_cast<std::size_t>(best)]);
    used[static_cast<std::size_t>(best)] = true;
  }
}

namespace {

// A pixel undistorted by fixed-point iteration of OpenCV's model (k1 k2 p1 p2 k3), written
// out here so that the test does not lean on cv::undistortPoints.
Eigen::Vector2d undistortPixel(const tb::CameraModel& c, const Eigen::Vector2d& u) {
  std::array<double, 5> d{};
  for (std::size_t i = 0; i < 5 && i < c.distortion.size(); ++i)
    d[i] = c.distortion[i];
  const double fx = c.K(0, 0), fy = c.K(1, 1), cx = c.K(0, 2), cy = c.K(1, 2);
  const double xd = (u.x() - cx) / fx, yd = (u.y() - cy) / fy;
  double x = xd, y = yd;
  for (int it = 0; it < 500; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {fx * x + cx, fy * y + cy};
}

// RMS distance of the points from their total-least-squares lines (the smallest singular
// vector of the centred points is the line's normal), every row and column of the 9x6
// board.
double svdLinearity(const std::vector<tb::Detection>& views, const tb::CameraModel& c) {
  double sum = 0;
  int count = 0;
  for (const auto& v : views) {
    std::vector<Eigen::Vector2d> u;
    for (const auto& p : v.points)
      u.push_back(undistortPixel(c, p));
    std::vector<std::vector<int>> lines;
    for (int i = 0; i < 6; ++i) {
      lines.emplace_back();
      for (int j = 0; j < 9; ++j)
        lines.back().push_back(i * 9 + j);
    }
    for (int j = 0; j < 9; ++j) {
      lines.emplace_back();
      for (int i = 0; i < 6; ++i)
        lines.back().push_back(i * 9 + j);
    }
    for (const auto& line : lines) {
      Eigen::MatrixXd A(static_cast<Eigen::Index>(line.size()), 2);
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (int k : line)
        mean += u[static_cast<std::size_t>(k)];
      mean /= static_cast<double>(line.size());
      for (std::size_t r = 0; r < line.size(); ++r)
        A.row(static_cast<Eigen::Index>(r)) =
            (u[static_cast<std::size_t>(line[r])] - mean).transpose();
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
      const Eigen::Vector2d normal = svd.matrixV().col(1);
      for (Eigen::Index r = 0; r < A.rows(); ++r) {
        const double dist = A.row(r).dot(normal);
        sum += dist * dist;
        ++count;
      }
    }
  }
  return std::sqrt(sum / count);
}

}  // namespace

// ROS's linearity error: small for the calibrated camera (the board's lines are straight
// once undistorted; what is left is corner noise, tenths of a pixel), several times larger
// with the distortion left out (the barrel bends them); equal to an independent
// computation (own undistortion, SVD line fits) to 1e-6 px.
TEST(Calibration, LinearityError) {
  const tb::CalibrationResult& r = defaultResult();
  ASSERT_EQ(r.perViewLinearity.size(), 13u);
  EXPECT_LT(r.linearity, 0.5);
  EXPECT_GT(r.linearity, 0.0);
  EXPECT_NEAR(r.linearity, svdLinearity(views(), r.camera), 1e-6);
  for (std::size_t i = 0; i < 13; ++i)
    EXPECT_NEAR(r.perViewLinearity[i], svdLinearity({views()[i]}, r.camera), 1e-6) << kNames[i];
  tb::CameraModel straight = r.camera;
  straight.distortion.clear();
  const tb::Linearity bent = tb::linearityError(views(), board(), straight);
  EXPECT_GT(bent.overall, 3.0 * r.linearity);
  EXPECT_NEAR(bent.overall, svdLinearity(views(), straight), 1e-6);
}

// interactive-calibration's frame rule picks the view maximising
// 0.1 · RMS_i + 0.9 · (Q without i − Q), recomputed here from the coverage counts.
TEST(Calibration, InteractiveFrameRuleDropsTheWorstView) {
  const tb::CalibrationResult& r = defaultResult();
  auto quality = [](const std::vector<tb::Detection>& vs) {
    std::array<double, 100> counts{};
    for (const auto& v : vs)
      for (const auto& p : v.points)
        counts[static_cast<std::size_t>(std::min(9, static_cast<int>(p.y() / 48)) * 10 +
                                        std::min(9, static_cast<int>(p.x() / 64)))] += 1;
    double mean = 0, var = 0;
    for (double c : counts)
      mean += c / 100;
    for (double c : counts)
      var += (c - mean) * (c - mean) / 100;
    return mean / (std::sqrt(var) + 1e-7);
  };
  const double all = quality(views());
  std::size_t expected = 0;
  double best = -1e300;
  for (std::size_t i = 0; i < 13; ++i) {
    std::vector<tb::Detection> without = views();
    without.erase(without.begin() + static_cast<std::ptrdiff_t>(i));
    const double value = 0.1 * r.perViewRms[i] + 0.9 * (quality(without) - all);
    if (value > best)
      best = value, expected = i;
  }
  EXPECT_EQ(tb::interactiveWorstView(r, views()), expected);
  EXPECT_THROW(tb::interactiveWorstView(r, {views()[0]}), tb::CalibrationError);
}
