#include "testbed/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace cubeplan::testbed {

namespace {

cv::Mat wrap(const Image& image) {
  return cv::Mat(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

Image toImage(const cv::Mat& m) {
  Image image;
  image.width = m.cols;
  image.height = m.rows;
  image.channels = m.channels();
  image.pixels.resize(static_cast<std::size_t>(m.cols) * m.rows * m.channels());
  const std::size_t row = static_cast<std::size_t>(m.cols) * m.channels();
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + row,
              image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row));
  return image;
}

cv::Mat toMat(const Eigen::Matrix3d& K) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m.at<double>(r, c) = K(r, c);
  return m;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

constexpr std::array<double, 4> kRosRanges = {0.7, 0.7, 0.4, 0.5};

}  // namespace

std::vector<Eigen::Vector3d> Board::objectPoints() const {
  std::vector<Eigen::Vector3d> p;
  p.reserve(static_cast<std::size_t>(points()));
  for (int i = 0; i < height; ++i)
    for (int j = 0; j < width; ++j) {
      const double x =
          kind == BoardKind::AsymmetricCircles ? (2 * j + i % 2) * spacing : j * spacing;
      p.emplace_back(x, i * spacing, 0.0);
    }
  return p;
}

void validateBoard(const Board& board) {
  if (board.width < 2 || board.height < 2 ||
      (board.kind == BoardKind::Chessboard && board.width < 3 && board.height < 3))
    throw CalibrationError("board: " + std::to_string(board.width) + "x" +
                           std::to_string(board.height) +
                           " is too small (at least 3x2 inner corners or circles)");
  if (board.width > 200 || board.height > 200)
    throw CalibrationError("board: " + std::to_string(board.width) + "x" +
                           std::to_string(board.height) + " is too large (at most 200x200)");
  if (!std::isfinite(board.spacing) || !(board.spacing > 0.0))
    throw CalibrationError("square size: must be a positive number of metres");
}

void parseBoardSize(const std::string& text, Board& board) {
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 4 ||
        !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw CalibrationError("board: '" + text +
                             "' is not WxH (inner corners, e.g. 9x6 for a 10 × 7 squares "
                             "chessboard)");
    return std::stoi(s);
  };
  if (x == std::string::npos)
    number("");
  Board b = board;
  b.width = number(text.substr(0, x));
  b.height = number(text.substr(x + 1));
  validateBoard(b);
  board = b;
}

int CalibrationFlags::openCvBits() const {
  return (fixAspectRatio ? cv::CALIB_FIX_ASPECT_RATIO : 0) |
         (zeroTangential ? cv::CALIB_ZERO_TANGENT_DIST : 0) | (fixK3 ? cv::CALIB_FIX_K3 : 0) |
         (rationalModel ? cv::CALIB_RATIONAL_MODEL : 0);
}

std::string CalibrationFlags::names() const {
  std::string s;
  auto add = [&](bool on, const char* name) {
    if (on)
      s += (s.empty() ? "" : ",") + std::string(name);
  };
  add(fixAspectRatio, "fix-aspect-ratio");
  add(zeroTangential, "zero-tangential");
  add(fixK3, "fix-k3");
  add(rationalModel, "rational-model");
  return s;
}

CalibrationFlags parseFlags(const std::string& text) {
  CalibrationFlags f;
  if (text.empty() || text == "none")
    return f;
  std::stringstream in(text);
  for (std::string name; std::getline(in, name, ',');) {
    if (name == "fix-aspect-ratio")
      f.fixAspectRatio = true;
    else if (name == "zero-tangential")
      f.zeroTangential = true;
    else if (name == "fix-k3")
      f.fixK3 = true;
    else if (name == "rational-model")
      f.rationalModel = true;
    else
      throw CalibrationError("flags: unknown flag '" + name +
                             "' (fix-aspect-ratio, zero-tangential, fix-k3, rational-model)");
  }
  return f;
}

Detection detectBoard(const Image& image, const Board& board) {
  if (image.empty())
    throw CalibrationError("detect: empty image");
  validateBoard(board);
  const cv::Mat view = wrap(image);
  cv::Mat grey;
  if (image.channels == 3)
    cv::cvtColor(view, grey, cv::COLOR_BGR2GRAY);
  else
    grey = view;
  Detection d;
  d.imageWidth = image.width;
  d.imageHeight = image.height;
  const cv::Size size(board.width, board.height);
  std::vector<cv::Point2f> points;
  if (board.kind == BoardKind::Chessboard) {
    d.found = cv::findChessboardCorners(
        grey, size, points,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (d.found)
      cv::cornerSubPix(grey, points, cv::Size(11, 11), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.1));
  } else {
    d.found = cv::findCirclesGrid(grey, size, points, cv::CALIB_CB_ASYMMETRIC_GRID);
  }
  if (d.found && static_cast<int>(points.size()) == board.points())
    for (const auto& p : points)
      d.points.emplace_back(p.x, p.y);
  else
    d.found = false;
  return d;
}

ViewMetrics viewMetrics(const Detection& d, const Board& board) {
  ViewMetrics m;
  if (!d.found || static_cast<int>(d.points.size()) != board.points())
    return m;
  const std::size_t w = static_cast<std::size_t>(board.width);
  const Eigen::Vector2d upLeft = d.points.front(), upRight = d.points[w - 1],
                        downRight = d.points.back(), downLeft = d.points[d.points.size() - w];
  // Area of the outer quadrilateral (half the cross product of its diagonals).
  const Eigen::Vector2d a = upRight - upLeft, b = downRight - upRight, c = downLeft - downRight;
  const Eigen::Vector2d p = b + c, q = a + b;
  const double area = std::abs(p.x() * q.y() - p.y() * q.x()) / 2.0;
  // Angle at the top-right corner between the top edge and the right edge.
  const Eigen::Vector2d ab = upLeft - upRight, cb = downRight - upRight;
  const double cosAngle =
      std::clamp(ab.dot(cb) / std::max(ab.norm() * cb.norm(), 1e-300), -1.0, 1.0);
  m.skew = std::min(1.0, 2.0 * std::abs(M_PI / 2.0 - std::acos(cosAngle)));
  const double border = std::sqrt(area);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& pt : d.points)
    mean += pt;
  mean /= static_cast<double>(d.points.size());
  const double W = d.imageWidth, H = d.imageHeight;
  m.x = std::clamp((mean.x() - border / 2.0) / (W - border), 0.0, 1.0);
  m.y = std::clamp((mean.y() - border / 2.0) / (H - border), 0.0, 1.0);
  m.size = std::sqrt(area / (W * H));
  return m;
}

double metricsDistance(const ViewMetrics& a, const ViewMetrics& b) {
  return std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.size - b.size) +
         std::abs(a.skew - b.skew);
}

bool isNovelView(const ViewMetrics& candidate, const std::vector<ViewMetrics>& kept,
                 double threshold) {
  return std::all_of(kept.begin(), kept.end(), [&](const ViewMetrics& k) {
    return metricsDistance(candidate, k) > threshold;
  });
}

RosProgress rosProgress(const std::vector<ViewMetrics>& views) {
  RosProgress r;
  std::vector<ViewMetrics> kept;
  for (const auto& v : views) {
    const bool keep = isNovelView(v, kept);
    r.kept.push_back(keep);
    if (keep)
      kept.push_back(v);
  }
  r.keptCount = static_cast<int>(kept.size());
  if (kept.empty())
    return r;
  std::array<double, 4> lo = kept.front().asArray(), hi = lo;
  for (const auto& v : kept) {
    const auto a = v.asArray();
    for (int i = 0; i < 4; ++i) {
      lo[static_cast<std::size_t>(i)] =
          std::min(lo[static_cast<std::size_t>(i)], a[static_cast<std::size_t>(i)]);
      hi[static_cast<std::size_t>(i)] =
          std::max(hi[static_cast<std::size_t>(i)], a[static_cast<std::size_t>(i)]);
    }
  }
  lo[2] = lo[3] = 0.0;  // ROS does not reward small boards or little skew
  bool full = true;
  for (std::size_t i = 0; i < 4; ++i) {
    r.bars[i] = std::min((hi[i] - lo[i]) / kRosRanges[i], 1.0);
    full = full && r.bars[i] >= 1.0;
  }
  r.enough = r.keptCount >= 40 || full;
  return r;
}

Coverage coverage(const std::vector<Detection>& views) {
  Coverage c;
  for (const auto& v : views) {
    if (!v.found)
      continue;
    const int stepX = std::max(1, v.imageWidth / Coverage::kGrid);
    const int stepY = std::max(1, v.imageHeight / Coverage::kGrid);
    for (const auto& p : v.points) {
      const int col = std::clamp(static_cast<int>(p.x() / stepX), 0, Coverage::kGrid - 1);
      const int row = std::clamp(static_cast<int>(p.y() / stepY), 0, Coverage::kGrid - 1);
      ++c.counts[static_cast<std::size_t>(row * Coverage::kGrid + col)];
    }
  }
  const double n = static_cast<double>(c.counts.size());
  const double mean = std::accumulate(c.counts.begin(), c.counts.end(), 0.0) / n;
  double var = 0.0;
  for (int k : c.counts)
    var += (k - mean) * (k - mean);
  c.quality = mean / (std::sqrt(var / n) + 1e-7);
  return c;
}

std::size_t CalibrationResult::worstView() const {
  return static_cast<std::size_t>(std::max_element(perViewRms.begin(), perViewRms.end()) -
                                  perViewRms.begin());
}

CalibrationRecord CalibrationResult::record() const {
  CalibrationRecord r;
  r.boardWidth = board.width;
  r.boardHeight = board.height;
  r.squareSize = board.spacing;
  r.aspectRatio = flags.aspectRatio;
  r.flags = flags.openCvBits();
  r.rms = rms;
  r.perViewRms = perViewRms;
  r.extrinsics = extrinsics;
  return r;
}

CalibrationResult calibrate(const std::vector<Detection>& views, const Board& board,
                            const CalibrationFlags& flags) {
  validateBoard(board);
  if (views.size() < 3)
    throw CalibrationError("calibrate: " + std::to_string(views.size()) +
                           " views with the board; at least 3 are needed");
  if (flags.fixAspectRatio && !(flags.aspectRatio > 0.0 && std::isfinite(flags.aspectRatio)))
    throw CalibrationError("flags: the fixed aspect ratio must be a positive number");
  const int width = views.front().imageWidth, height = views.front().imageHeight;
  std::vector<cv::Point3f> object;
  for (const auto& p : board.objectPoints())
    object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  std::vector<std::vector<cv::Point3f>> objectPoints;
  std::vector<std::vector<cv::Point2f>> imagePoints;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Detection& v = views[i];
    if (!v.found || static_cast<int>(v.points.size()) != board.points())
      throw CalibrationError("calibrate: view " + std::to_string(i + 1) + " has no complete board");
    if (v.imageWidth != width || v.imageHeight != height)
      throw CalibrationError("calibrate: view " + std::to_string(i + 1) + " is " +
                             std::to_string(v.imageWidth) + "x" + std::to_string(v.imageHeight) +
                             ", the first view " + std::to_string(width) + "x" +
                             std::to_string(height) + " (one camera, one image size)");
    std::vector<cv::Point2f> pts;
    for (const auto& p : v.points)
      pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    imagePoints.push_back(std::move(pts));
    objectPoints.push_back(object);
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  if (flags.fixAspectRatio)
    K.at<double>(0, 0) = flags.aspectRatio;
  cv::Mat D = cv::Mat::zeros(flags.rationalModel ? 8 : 5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat stdIntrinsics, stdExtrinsics, perView;
  CalibrationResult r;
  try {
    r.rms = cv::calibrateCamera(objectPoints, imagePoints, cv::Size(width, height), K, D, rvecs,
                                tvecs, stdIntrinsics, stdExtrinsics, perView, flags.openCvBits());
  } catch (const cv::Exception& e) {
    throw CalibrationError("calibrate: OpenCV could not calibrate these views (" + e.err + ")");
  }
  if (!cv::checkRange(K) || !cv::checkRange(D) || !std::isfinite(r.rms))
    throw CalibrationError(
        "calibrate: the calibration did not converge (non-finite result); "
        "add views with the board tilted and in different places");
  r.board = board;
  r.flags = flags;
  r.camera.width = width;
  r.camera.height = height;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.camera.K(i, j) = K.at<double>(i, j);
  for (int i = 0; i < D.rows; ++i)
    r.camera.distortion.push_back(D.at<double>(i));
  auto sigma = [&](int i) {
    const double s = stdIntrinsics.at<double>(i);
    return std::isfinite(s) ? 1.96 * s : 0.0;
  };
  // With the aspect ratio fixed fx is aspectRatio · fy: its interval is fy's, scaled.
  r.fx = {r.camera.K(0, 0), flags.fixAspectRatio ? flags.aspectRatio * sigma(1) : sigma(0)};
  r.fy = {r.camera.K(1, 1), sigma(1)};
  r.cx = {r.camera.K(0, 2), sigma(2)};
  r.cy = {r.camera.K(1, 2), sigma(3)};
  for (int i = 0; i < D.rows; ++i)
    r.distortion.push_back({D.at<double>(i), sigma(4 + i)});
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    r.perViewRms.push_back(perView.at<double>(static_cast<int>(i)));
    std::array<double, 6> e{};
    for (int k = 0; k < 3; ++k) {
      e[static_cast<std::size_t>(k)] = rvecs[i].at<double>(k);
      e[static_cast<std::size_t>(k + 3)] = tvecs[i].at<double>(k);
    }
    r.extrinsics.push_back(e);
  }
  const Linearity lin = linearityError(views, board, r.camera);
  r.perViewLinearity = lin.perView;
  r.linearity = lin.overall;
  return r;
}

Linearity linearityError(const std::vector<Detection>& views, const Board& board,
                         const CameraModel& camera) {
  // The board's lines: indices of the object points sharing a y (rows) or an x (columns).
  const std::vector<Eigen::Vector3d> object = board.objectPoints();
  std::vector<std::vector<int>> lines;
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<std::pair<double, int>> byCoord;
    for (std::size_t i = 0; i < object.size(); ++i)
      byCoord.emplace_back(object[i][1 - axis], static_cast<int>(i));
    std::stable_sort(byCoord.begin(), byCoord.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    const double tol = 1e-9 * std::max(1.0, board.spacing);
    for (std::size_t k = 0; k < byCoord.size();) {
      std::size_t e = k;
      std::vector<int> line;
      while (e < byCoord.size() && std::abs(byCoord[e].first - byCoord[k].first) <= tol)
        line.push_back(byCoord[e++].second);
      if (line.size() >= 3)
        lines.push_back(std::move(line));
      k = e;
    }
  }
  Linearity out;
  const cv::Mat K = toMat(camera.K);
  double sumAll = 0.0;
  std::size_t countAll = 0;
  for (const Detection& v : views) {
    if (!v.found || v.points.size() != object.size()) {
      out.perView.push_back(0.0);
      continue;
    }
    std::vector<cv::Point2d> src, dst;
    for (const auto& p : v.points)
      src.emplace_back(p.x(), p.y());
    if (camera.distortion.empty())
      dst = src;
    else
      cv::undistortPoints(
          src, dst, K, camera.distortion, cv::noArray(), K,
          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
    double sum = 0.0;
    std::size_t count = 0;
    for (const auto& line : lines) {
      std::vector<cv::Point2d> pts;
      for (int i : line)
        pts.push_back(dst[static_cast<std::size_t>(i)]);
      cv::Vec4d l;  // (vx, vy, x0, y0): unit direction and a point on the line
      cv::fitLine(pts, l, cv::DIST_L2, 0, 1e-9, 1e-9);
      for (const auto& p : pts) {
        const double d = (p.x - l[2]) * l[1] - (p.y - l[3]) * l[0];
        sum += d * d;
        ++count;
      }
    }
    out.perView.push_back(count ? std::sqrt(sum / static_cast<double>(count)) : 0.0);
    sumAll += sum;
    countAll += count;
  }
  out.overall = countAll ? std::sqrt(sumAll / static_cast<double>(countAll)) : 0.0;
  return out;
}

std::size_t interactiveWorstView(const CalibrationResult& result,
                                 const std::vector<Detection>& views, double alpha) {
  if (views.empty() || views.size() != result.perViewRms.size())
    throw CalibrationError("interactiveWorstView: " + std::to_string(views.size()) +
                           " views for a calibration of " +
                           std::to_string(result.perViewRms.size()));
  const double all = coverage(views).quality;
  std::size_t worst = 0;
  double worstValue = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < views.size(); ++i) {
    std::vector<Detection> without;
    without.reserve(views.size() - 1);
    for (std::size_t k = 0; k < views.size(); ++k)
      if (k != i)
        without.push_back(views[k]);
    const double value =
        result.perViewRms[i] * alpha + (coverage(without).quality - all) * (1.0 - alpha);
    if (value > worstValue) {
      worstValue = value;
      worst = i;
    }
  }
  return worst;
}

Verdict interactiveCalibrationVerdict(const CalibrationResult& r, const Coverage& c) {
  Verdict v;
  const std::size_t n = r.perViewRms.size();
  std::vector<std::string> failed;
  auto check = [&](bool pass, const std::string& text) {
    v.checks.push_back(text + (pass ? ": met" : ": NOT met"));
    if (!pass)
      failed.push_back(text);
  };
  check(n > 10, std::to_string(n) + " views (needs more than 10)");
  double worstRel = 0.0;
  const char* worstName = "fx";
  for (const auto& [name, e] :
       {std::pair<const char*, Estimate>{"fx", r.fx}, {"fy", r.fy}, {"cx", r.cx}, {"cy", r.cy}}) {
    const double rel = e.halfWidth / std::abs(e.value);
    if (rel >= worstRel) {
      worstRel = rel;
      worstName = name;
    }
  }
  check(worstRel < 0.05, "widest 95 % interval of fx, fy, cx, cy: " + std::string(worstName) +
                             " ±" + fixed(100.0 * worstRel, 2) + " % (needs below 5 %)");
  // σ/|k| ≤ 1 for k1, k2, p1, p2, k3 (a coefficient held at 0 by a flag is not judged).
  const char* dNames[] = {"k1", "k2", "p1", "p2", "k3"};
  std::string loose;
  for (std::size_t i = 0; i < std::min<std::size_t>(5, r.distortion.size()); ++i) {
    const Estimate& e = r.distortion[i];
    if (e.halfWidth == 0.0)
      continue;
    if (e.halfWidth / 1.96 > std::abs(e.value))
      loose += (loose.empty() ? "" : ", ") + std::string(dNames[i]);
  }
  check(loose.empty(), loose.empty() ? "every distortion coefficient larger than its σ"
                                     : "distortion coefficients smaller than their σ: " + loose);
  check(r.rms < 0.5, "RMS " + fixed(r.rms, 3) + " px (needs below 0.5 px)");
  check(c.quality > 1.8, "coverage quality " + fixed(c.quality, 2) +
                             " (mean / σ of corners per cell of a 10 × 10 grid; needs above 1.8)");
  v.enough = failed.empty();
  if (v.enough) {
    v.summary = "Enough by OpenCV interactive-calibration's rules.";
  } else {
    v.summary = "NOT enough by OpenCV interactive-calibration's rules: ";
    for (std::size_t i = 0; i < failed.size(); ++i)
      v.summary += (i ? "; " : "") + failed[i];
    v.summary += ".";
  }
  return v;
}

Verdict rosVerdict(const RosProgress& p) {
  Verdict v;
  v.checks.push_back(std::to_string(p.keptCount) +
                     " views kept by the L1 > 0.2 rule (40 are enough on their own): " +
                     (p.keptCount >= 40 ? "met" : "NOT met"));
  std::string empty;
  for (std::size_t i = 0; i < 4; ++i) {
    v.checks.push_back(std::string(kRosBarNames[i]) + " bar " + fixed(100.0 * p.bars[i], 0) + " %" +
                       (p.bars[i] >= 1.0 ? ": full" : ": NOT full"));
    if (p.bars[i] < 1.0)
      empty += (empty.empty() ? "" : ", ") + std::string(kRosBarNames[i]) + " " +
               fixed(100.0 * p.bars[i], 0) + " %";
  }
  v.enough = p.enough;
  if (p.enough)
    v.summary = "Enough by ROS camera_calibration's rules (CALIBRATE would be offered).";
  else
    v.summary = "NOT enough by ROS camera_calibration's rules: " + std::to_string(p.keptCount) +
                " views kept (40 needed) and bars not full (" + empty +
                "); move and tilt the board to fill them.";
  return v;
}

Image undistort(const Image& image, const CameraModel& camera) {
  if (image.empty())
    return image;
  validateCamera(camera);
  if (image.width != camera.width || image.height != camera.height)
    throw CalibrationError("undistort: the image is " + std::to_string(image.width) + "x" +
                           std::to_string(image.height) + ", the camera " +
                           std::to_string(camera.width) + "x" + std::to_string(camera.height));
  const cv::Mat K = toMat(camera.K);
  const cv::Mat D(camera.distortion, true);
  const cv::Size size(image.width, image.height);
  const cv::Mat newK = cv::getOptimalNewCameraMatrix(K, D, size, 0.0, size);
  cv::Mat out;
  cv::undistort(wrap(image), out, K, D, newK);
  return toImage(out);
}

}  // namespace cubeplan::testbed
