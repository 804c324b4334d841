#include "testbed/led_tracker.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "planner/so3.hpp"
#include "testbed/led_renderer.hpp"

namespace cubeplan::testbed {

namespace so3 = planner::so3;

namespace {

// ---------------------------------------------------------------------------------------
// Real roots of a polynomial c[0] + c[1] x + ... + c[n] x^n (n ≤ 4): a quadratic in
// closed form; above, the roots of the derivative split the line into monotonic pieces,
// each bracketed and solved by Newton's method kept inside the bracket (a bisection step
// whenever Newton would leave it), a few iterations where bisection alone took fifty.

double evalPoly(const double* c, int n, double x) {
  double v = c[n];
  for (int i = n - 1; i >= 0; --i)
    v = v * x + c[i];
  return v;
}

// The value and the derivative at x (Horner).
void evalPolyD(const double* c, int n, double x, double& f, double& df) {
  f = c[n];
  df = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    df = df * x + f;
    f = f * x + c[i];
  }
}

// At most this many roots are returned (near-double roots may be listed twice).
constexpr int kMaxRoots = 8;

// A near-zero of c at a critical point x (a near double root the sign test cannot see).
bool vanishesAt(const double* c, int n, double x) {
  double size = 0.0, power = 1.0;
  for (int j = 0; j <= n; ++j, power *= std::abs(x))
    size += std::abs(c[j]) * power;
  return std::abs(evalPoly(c, n, x)) <= 1e-9 * size;
}

int realRoots(const double* c, int n, double* roots) {
  while (n > 0 && std::abs(c[n]) <= 1e-14 * (std::abs(c[0]) + std::abs(c[n - 1]) + 1e-300))
    --n;
  if (n <= 0)
    return 0;
  if (n == 1) {
    roots[0] = -c[0] / c[1];
    return 1;
  }
  if (n == 2) {
    const double disc = c[1] * c[1] - 4.0 * c[2] * c[0];
    if (disc < 0.0) {
      const double vertex = -c[1] / (2.0 * c[2]);
      if (!vanishesAt(c, 2, vertex))
        return 0;
      roots[0] = vertex;
      return 1;
    }
    const double q = -0.5 * (c[1] + std::copysign(std::sqrt(disc), c[1]));
    roots[0] = q / c[2];
    if (q == 0.0)
      return 1;
    roots[1] = c[0] / q;
    return 2;
  }
  double bound = 0.0;  // Cauchy's bound on the roots' magnitude
  for (int i = 0; i < n; ++i)
    bound = std::max(bound, std::abs(c[i] / c[n]));
  bound += 1.0;
  double d[4];
  for (int i = 1; i <= n; ++i)
    d[i - 1] = i * c[i];
  double critical[kMaxRoots];
  const int m = realRoots(d, n - 1, critical);
  for (int i = 1; i < m; ++i)  // insertion sort of a few values
    for (int j = i; j > 0 && critical[j - 1] > critical[j]; --j)
      std::swap(critical[j - 1], critical[j]);
  double edges[kMaxRoots + 2];
  int e = 0;
  edges[e++] = -bound;
  for (int i = 0; i < m; ++i)
    if (critical[i] > -bound && critical[i] < bound)
      edges[e++] = critical[i];
  edges[e++] = bound;
  int count = 0;
  for (int i = 1; i + 1 < e; ++i)
    if (vanishesAt(c, n, edges[i]) && count < kMaxRoots)
      roots[count++] = edges[i];
  for (int i = 0; i + 1 < e && count < kMaxRoots; ++i) {
    double lo = edges[i], hi = edges[i + 1];
    const double flo = evalPoly(c, n, lo), fhi = evalPoly(c, n, hi);
    if (flo == 0.0) {
      if (count == 0 || roots[count - 1] != lo)
        roots[count++] = lo;
      continue;
    }
    if ((flo < 0) == (fhi < 0) || fhi == 0.0)
      continue;
    double x = 0.5 * (lo + hi);
    for (int it = 0; it < 100; ++it) {
      double f = 0.0, df = 0.0;
      evalPolyD(c, n, x, f, df);
      if (f == 0.0)
        break;
      if ((f < 0) == (flo < 0))
        lo = x;
      else
        hi = x;
      double next = x - f / df;
      if (!(next > lo && next < hi))  // also NaN (df = 0)
        next = 0.5 * (lo + hi);
      const bool settled = std::abs(next - x) <= 1e-15 * (1.0 + std::abs(x)) ||
                           hi - lo <= 1e-14 * (1.0 + std::abs(lo));
      x = next;
      if (settled)
        break;
    }
    roots[count++] = x;
  }
  return count;
}

// Products of polynomials with coefficient arrays (low order first).
template <std::size_t A, std::size_t B>
std::array<double, A + B - 1> mul(const std::array<double, A>& a, const std::array<double, B>& b) {
  std::array<double, A + B - 1> r{};
  for (std::size_t i = 0; i < A; ++i)
    for (std::size_t j = 0; j < B; ++j)
      r[i + j] += a[i] * b[j];
  return r;
}

// Orthonormal frame of a triangle: x along p0→p1, z normal to the triangle.
Eigen::Matrix3d triangleFrame(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& p2) {
  const Eigen::Vector3d x = (p1 - p0).normalized();
  const Eigen::Vector3d z = x.cross(p2 - p0).normalized();
  Eigen::Matrix3d F;
  F << x, z.cross(x), z;
  return F;
}

cv::Matx33d toCv(const Eigen::Matrix3d& K) {
  return cv::Matx33d(K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), K(2, 0), K(2, 1),
                     K(2, 2));
}

// A pinhole projection (undistorted pixels) of a camera-frame point.
Eigen::Vector2d pinhole(const Eigen::Matrix3d& K, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = K * p;
  return {q.x() / q.z(), q.y() / q.z()};
}

}  // namespace

// ---------------------------------------------------------------------------------------
// P3P. Unknown distances s1, s2, s3 along the bearings; with s2 = u s1, s3 = v s1 the law
// of cosines for the three sides a = |X2X3|, b = |X1X3|, c = |X1X2| gives u as a rational
// function of v and a quartic in v (Grunert 1841, as in Haralick et al. 1994).

int solveP3P(const std::array<Eigen::Vector3d, 3>& X, const std::array<Eigen::Vector3d, 3>& f,
             std::array<Eigen::Matrix3d, 4>& Rout, std::array<Eigen::Vector3d, 4>& tout) {
  const double a2 = (X[1] - X[2]).squaredNorm();
  const double b2 = (X[0] - X[2]).squaredNorm();
  const double c2 = (X[0] - X[1]).squaredNorm();
  if (a2 <= 0 || b2 <= 0 || c2 <= 0)
    return 0;
  const double ca = f[1].dot(f[2]), cb = f[0].dot(f[2]), cg = f[0].dot(f[1]);
  const double k = (a2 - c2) / b2;
  const double r = c2 / b2;
  // N(v) = k (1 + v² − 2 v cβ) − v² + 1, D(v) = 2 (cγ − v cα), u = N / D.
  const std::array<double, 3> N{k + 1.0, -2.0 * k * cb, k - 1.0};
  const std::array<double, 2> D{2.0 * cg, -2.0 * ca};
  const std::array<double, 3> Q{1.0, -2.0 * cb, 1.0};  // 1 + v² − 2 v cβ
  // (3)/(2) times D²: D² + N² − 2 cγ N D − r Q D² = 0.
  const auto D2 = mul(D, D);
  const auto N2 = mul(N, N);
  const auto ND = mul(N, D);
  const auto QD2 = mul(Q, D2);
  double poly[5];
  for (std::size_t i = 0; i < 5; ++i)
    poly[i] = (i < 3 ? D2[i] : 0.0) + N2[i] - 2.0 * cg * (i < 4 ? ND[i] : 0.0) - r * QD2[i];
  double vs[kMaxRoots];
  const int nv = realRoots(poly, 4, vs);
  int count = 0;
  const Eigen::Matrix3d Fx = triangleFrame(X[0], X[1], X[2]);
  for (int i = 0; i < nv; ++i) {
    const double v = vs[i];
    if (!(v > 0))
      continue;
    const double q = 1.0 + v * v - 2.0 * v * cb;
    if (q <= 0)
      continue;
    const double s1 = std::sqrt(b2 / q);
    const double d = D[0] + D[1] * v;
    double u;
    if (std::abs(d) > 1e-10) {
      u = (N[0] + N[1] * v + N[2] * v * v) / d;
    } else {  // u from (3) directly: u² − 2 cγ u + 1 − r q = 0, the root that fits (1)
      const double disc = cg * cg - 1.0 + r * q;
      if (disc < 0)
        continue;
      const double u1 = cg + std::sqrt(disc), u2 = cg - std::sqrt(disc);
      auto misfit = [&](double uu) {
        return std::abs(uu * uu + v * v - 2 * uu * v * ca - a2 / b2 * q);
      };
      u = misfit(u1) < misfit(u2) ? u1 : u2;
    }
    if (!(u > 0))
      continue;
    // Gauss–Newton on the three laws of cosines polishes the distances (the quartic loses
    // digits near double roots).
    Eigen::Vector3d sd(s1, u * s1, v * s1);
    for (int it = 0; it < 3; ++it) {
      const Eigen::Vector3d F(sd[1] * sd[1] + sd[2] * sd[2] - 2 * sd[1] * sd[2] * ca - a2,
                              sd[0] * sd[0] + sd[2] * sd[2] - 2 * sd[0] * sd[2] * cb - b2,
                              sd[0] * sd[0] + sd[1] * sd[1] - 2 * sd[0] * sd[1] * cg - c2);
      Eigen::Matrix3d J;
      J << 0, 2 * sd[1] - 2 * sd[2] * ca, 2 * sd[2] - 2 * sd[1] * ca, 2 * sd[0] - 2 * sd[2] * cb, 0,
          2 * sd[2] - 2 * sd[0] * cb, 2 * sd[0] - 2 * sd[1] * cg, 2 * sd[1] - 2 * sd[0] * cg, 0;
      const Eigen::Vector3d step = J.partialPivLu().solve(F);
      if (!step.allFinite())
        break;
      sd -= step;
    }
    if (!(sd.minCoeff() > 0))
      continue;
    const Eigen::Vector3d P0 = sd[0] * f[0], P1 = sd[1] * f[1], P2 = sd[2] * f[2];
    // The three sides must come out right (drops spurious roots).
    const double scale = std::max({a2, b2, c2});
    if (std::abs((P1 - P2).squaredNorm() - a2) > 1e-6 * scale ||
        std::abs((P0 - P2).squaredNorm() - b2) > 1e-6 * scale ||
        std::abs((P0 - P1).squaredNorm() - c2) > 1e-6 * scale)
      continue;
    const Eigen::Matrix3d Fp = triangleFrame(P0, P1, P2);
    if (!Fp.allFinite())
      continue;
    bool duplicate = false;
    for (int j = 0; j < count; ++j)
      duplicate = duplicate ||
                  (tout[static_cast<std::size_t>(j)] - (P0 - Fp * Fx.transpose() * X[0])).norm() <
                      1e-7 * P0.norm();
    if (duplicate)
      continue;
    Rout[static_cast<std::size_t>(count)] = Fp * Fx.transpose();
    tout[static_cast<std::size_t>(count)] = P0 - Rout[static_cast<std::size_t>(count)] * X[0];
    if (++count == 4)
      break;
  }
  return count;
}

// ---------------------------------------------------------------------------------------
// Detection.

LedDetection detectLeds(const Image& image, const CameraModel& camera,
                        const LedDetectorOptions& o) {
  LedDetection out;
  auto refuse = [&](PoseStatus s, std::string reason) {
    out.status = s;
    out.reason = std::move(reason);
    return out;
  };
  if (image.empty())
    return refuse(PoseStatus::WrongSize, "empty image");
  if (image.width != camera.width || image.height != camera.height)
    return refuse(PoseStatus::WrongSize, "image is " + std::to_string(image.width) + "×" +
                                             std::to_string(image.height) + ", the camera " +
                                             std::to_string(camera.width) + "×" +
                                             std::to_string(camera.height));
  if ((image.channels != 1 && image.channels != 3) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
    return refuse(PoseStatus::WrongSize, "image buffer is not " + std::to_string(image.width) +
                                             "×" + std::to_string(image.height) +
                                             " grey or B, G, R pixels");
  cv::Mat grey;
  {
    const cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
    if (image.channels == 3)
      cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
    else
      grey = m;
  }
  // Background level and noise from the histogram: median and 1.4826 × the median
  // absolute deviation (robust to the spots).
  std::array<std::int64_t, 256> hist{};
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x)
      ++hist[row[x]];
  }
  const std::int64_t total = static_cast<std::int64_t>(grey.rows) * grey.cols;
  auto medianOf = [&](const std::array<std::int64_t, 256>& h) {
    std::int64_t acc = 0;
    for (int i = 0; i < 256; ++i)
      if ((acc += h[static_cast<std::size_t>(i)]) * 2 >= total)
        return i;
    return 255;
  };
  const int median = medianOf(hist);
  std::array<std::int64_t, 256> dev{};
  for (int i = 0; i < 256; ++i)
    dev[static_cast<std::size_t>(std::abs(i - median))] += hist[static_cast<std::size_t>(i)];
  int brightest = 255;
  while (brightest > 0 && hist[static_cast<std::size_t>(brightest)] == 0)
    --brightest;
  std::int64_t saturated = 0;
  for (int i = 250; i < 256; ++i)
    saturated += hist[static_cast<std::size_t>(i)];
  out.background = median;
  out.noise = 1.4826 * std::max(medianOf(dev), 1);
  out.threshold = median + std::max(o.minContrast, o.noiseFactor * out.noise);
  const double satFraction = static_cast<double>(saturated) / static_cast<double>(total);
  if (satFraction > o.maxSaturatedFraction || median + o.minContrast >= 255.0) {
    std::ostringstream s;
    s.precision(3);
    s << "saturated image: " << 100.0 * satFraction << " % of the pixels at 250 DN or more, "
      << "background " << median << " DN";
    return refuse(PoseStatus::SaturatedImage, s.str());
  }
  if (brightest < o.minPeak)
    return refuse(PoseStatus::BlackImage, "black image: the brightest pixel is " +
                                              std::to_string(brightest) + " DN (below " +
                                              std::to_string(o.minPeak) + ")");
  cv::Mat binary, labels, stats, centroids;
  cv::threshold(grey, binary, std::floor(out.threshold), 255, cv::THRESH_BINARY);
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  for (int c = 1; c < n; ++c) {
    const int area = stats.at<int>(c, cv::CC_STAT_AREA);
    const int bw = stats.at<int>(c, cv::CC_STAT_WIDTH);
    const int bh = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    if (area < o.minArea || area > o.maxArea || std::max(bw, bh) > o.maxAspect * std::min(bw, bh))
      continue;
    // The centroid over the bounding box grown by 2 px (the spot's faint tail), weights
    // the pixel minus the background, pixels of other components left out.
    const int x0 = std::max(0, stats.at<int>(c, cv::CC_STAT_LEFT) - 2);
    const int y0 = std::max(0, stats.at<int>(c, cv::CC_STAT_TOP) - 2);
    const int x1 = std::min(grey.cols - 1, stats.at<int>(c, cv::CC_STAT_LEFT) + bw + 1);
    const int y1 = std::min(grey.rows - 1, stats.at<int>(c, cv::CC_STAT_TOP) + bh + 1);
    double sw = 0.0, sx = 0.0, sy = 0.0, peak = 0.0;
    for (int y = y0; y <= y1; ++y) {
      const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
      const int* lab = labels.ptr<int>(y);
      for (int x = x0; x <= x1; ++x) {
        if (lab[x] != 0 && lab[x] != c)
          continue;
        const double w = row[x] - out.background;
        sw += w;
        sx += w * x;
        sy += w * y;
        peak = std::max(peak, w);
      }
    }
    if (sw <= 0)
      continue;
    LedSpot s;
    s.pixel = Eigen::Vector2d(sx / sw, sy / sw);
    s.area = area;
    s.peak = peak;
    s.flux = sw;
    out.spots.push_back(s);
  }
  std::sort(out.spots.begin(), out.spots.end(), [](const LedSpot& a, const LedSpot& b) {
    if (a.flux != b.flux)
      return a.flux > b.flux;
    return a.pixel.y() != b.pixel.y() ? a.pixel.y() < b.pixel.y() : a.pixel.x() < b.pixel.x();
  });
  const int keep = std::clamp(o.maxSpots, 0, 32);  // the cold start's spot masks are 32 bits
  if (static_cast<int>(out.spots.size()) > keep)
    out.spots.resize(static_cast<std::size_t>(keep));

  if (!out.spots.empty()) {
    std::vector<cv::Point2d> src, dst;
    for (const LedSpot& s : out.spots)
      src.emplace_back(s.pixel.x(), s.pixel.y());
    const cv::Matx33d K = toCv(camera.K);
    if (camera.distortion.empty())
      dst = src;
    else
      // Iterated to 1e-10 px rather than OpenCV's default five iterations, which leave
      // hundredths of a pixel at the image corners.
      cv::undistortPoints(
          src, dst, K, camera.distortion, cv::noArray(), K,
          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
    for (std::size_t i = 0; i < dst.size(); ++i)
      out.spots[i].undistorted = Eigen::Vector2d(dst[i].x, dst[i].y);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// The tracker.

namespace {

using Matches = std::vector<int>;  // spot of each LED, −1 if none

struct Fit {
  bool ok = false;
  PoseStatus status = PoseStatus::NoVehicle;
  std::string reason;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Matches matches;
  int inliers = 0;
  double rms = 0.0;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

struct Context {
  const CameraModel& camera;
  const LedTrackerOptions& options;
  const std::vector<LedSpot>& spots;
};

// SQPnP, refined by Levenberg–Marquardt, on body points seen at pinhole pixels; false
// with the reason when the solver finds nothing or throws.
bool solveSqpnpLm(const Eigen::Matrix3d& Km, const std::vector<Eigen::Vector3d>& body,
                  const std::vector<Eigen::Vector2d>& px, Eigen::Matrix3d& R, Eigen::Vector3d& t,
                  std::string& reason) {
  const cv::Matx33d K = toCv(Km);
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t i = 0; i < body.size(); ++i) {
    obj.emplace_back(body[i].x(), body[i].y(), body[i].z());
    img.emplace_back(px[i].x(), px[i].y());
  }
  cv::Mat rvec(3, 1, CV_64F), tvec(3, 1, CV_64F);
  try {
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP)) {
      reason = "SQPnP found no pose for the matched LEDs";
      return false;
    }
    rvec.convertTo(rvec, CV_64F);
    tvec.convertTo(tvec, CV_64F);
    cv::solvePnPRefineLM(obj, img, K, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception& e) {
    reason = std::string("the pose solver failed: ") + e.what();
    return false;
  }
  cv::Matx33d Rcv;
  cv::Rodrigues(rvec, Rcv);
  for (int r = 0; r < 3; ++r) {
    t[r] = tvec.at<double>(r);
    for (int c = 0; c < 3; ++c)
      R(r, c) = Rcv(r, c);
  }
  return true;
}

// The covariance of [δθ; δt] at (R, t): σ² (JᵀJ)⁻¹, J the Jacobian of the pinhole pixels,
// σ² = SSR / (2N − 6) but at least minSigmaPx²; `rms` gets the RMS residual.
Eigen::Matrix<double, 6, 6> poseCovariance(const Eigen::Matrix3d& Km,
                                           const std::vector<Eigen::Vector3d>& body,
                                           const std::vector<Eigen::Vector2d>& px,
                                           const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                           double minSigmaPx, double& rms) {
  double ssr = 0.0;
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < body.size(); ++i) {
    const Eigen::Vector3d rx = R * body[i];
    const Eigen::Vector3d p = rx + t;
    ssr += (px[i] - pinhole(Km, p)).squaredNorm();
    const double z = p.z();
    Eigen::Matrix<double, 2, 3> dudp;
    dudp << Km(0, 0) / z, Km(0, 1) / z, -(Km(0, 0) * p.x() + Km(0, 1) * p.y()) / (z * z), 0.0,
        Km(1, 1) / z, -Km(1, 1) * p.y() / (z * z);
    Eigen::Matrix<double, 3, 6> dpdx;
    dpdx << -so3::hat(rx), Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 2, 6> J = dudp * dpdx;
    JtJ += J.transpose() * J;
  }
  const int n = static_cast<int>(body.size());
  rms = n > 0 ? std::sqrt(ssr / n) : 0.0;
  const int dof = 2 * n - 6;
  const double sigma2 = std::max(dof > 0 ? ssr / dof : 0.0, minSigmaPx * minSigmaPx);
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JtJ);
  return sigma2 * ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
}

// Matches each LED of `leds` at (R, t) to the nearest free spot within `radius` px, one
// spot per LED, nearest pairs first. `available[s]` says whether spot s may be used.
Matches matchNearest(const Context& ctx, const std::vector<Eigen::Vector3d>& leds,
                     const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double radius,
                     const std::vector<bool>& available) {
  struct Pair {
    double d2;
    int led, spot;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < leds.size(); ++i) {
    const Eigen::Vector3d p = R * leds[i] + t;
    if (p.z() <= 1e-6)
      continue;
    const Eigen::Vector2d u = pinhole(ctx.camera.K, p);
    for (std::size_t s = 0; s < ctx.spots.size(); ++s) {
      if (!available[s])
        continue;
      const double d2 = (ctx.spots[s].undistorted - u).squaredNorm();
      if (d2 <= radius * radius)
        pairs.push_back({d2, static_cast<int>(i), static_cast<int>(s)});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d2 != b.d2 ? a.d2 < b.d2 : (a.led != b.led ? a.led < b.led : a.spot < b.spot);
  });
  Matches m(leds.size(), -1);
  std::vector<bool> taken(ctx.spots.size(), false);
  for (const Pair& p : pairs)
    if (m[static_cast<std::size_t>(p.led)] < 0 && !taken[static_cast<std::size_t>(p.spot)]) {
      m[static_cast<std::size_t>(p.led)] = p.spot;
      taken[static_cast<std::size_t>(p.spot)] = true;
    }
  return m;
}

int countMatches(const Matches& m) {
  return static_cast<int>(std::count_if(m.begin(), m.end(), [](int s) { return s >= 0; }));
}

// SQPnP on the matched LEDs, refined by Levenberg–Marquardt, the matches redone at the
// refined pose (within hitPx) until they settle; then the residual, the covariance and
// the gates.
Fit fitPose(const Context& ctx, const LedVehicle& v, int minInliers, Matches matches,
            const std::vector<bool>& available) {
  Fit fit;
  std::vector<bool> rejected(v.leds.size(), false);
  for (int round = 0; round < 6; ++round) {
    const int count = countMatches(matches);
    if (count < 4) {
      fit.status = count == 0 ? PoseStatus::NoVehicle : PoseStatus::TooFewLeds;
      fit.reason = std::to_string(count) + " of " + std::to_string(v.leds.size()) +
                   " LEDs matched, a pose needs " + std::to_string(minInliers);
      return fit;
    }
    std::vector<Eigen::Vector3d> obj;
    std::vector<Eigen::Vector2d> img;
    for (std::size_t i = 0; i < matches.size(); ++i)
      if (matches[i] >= 0) {
        obj.push_back(v.leds[i]);
        img.push_back(ctx.spots[static_cast<std::size_t>(matches[i])].undistorted);
      }
    std::string why;
    if (!solveSqpnpLm(ctx.camera.K, obj, img, fit.R, fit.t, why)) {
      fit.status = PoseStatus::PoorFit;
      fit.reason = why;
      return fit;
    }
    // Matches redone at the refined pose; then the worst residual above outlierPx (a
    // merged or stray spot) is dropped for good.
    Matches again = matchNearest(ctx, v.leds, fit.R, fit.t, ctx.options.hitPx, available);
    for (std::size_t i = 0; i < again.size(); ++i)
      if (rejected[i])
        again[i] = -1;
    // A spot that an unmatched LED's reprojection also falls on (within hitPx) may be two
    // LEDs' spots merged into one, its centre between them (a bias of up to a pixel that
    // the 1 px residual test cannot see): it is not used while 5 LEDs or more remain, and
    // after such a drop the residual test leaves 5 as well.
    std::vector<Eigen::Vector2d> reproj(v.leds.size());
    for (std::size_t i = 0; i < v.leds.size(); ++i)
      reproj[i] = pinhole(ctx.camera.K, fit.R * v.leds[i] + fit.t);
    const Matches unshared = again;
    bool merged = false;
    for (std::size_t i = 0; i < again.size(); ++i) {
      if (unshared[i] < 0)
        continue;
      const Eigen::Vector2d& u = ctx.spots[static_cast<std::size_t>(unshared[i])].undistorted;
      for (std::size_t j = 0; j < again.size(); ++j)
        if (j != i && unshared[j] < 0 && (reproj[j] - u).norm() <= ctx.options.hitPx &&
            countMatches(again) > 5) {
          merged = true;
          again[i] = -1;
          rejected[i] = true;
          break;
        }
    }
    int worst = -1;
    double worstD = ctx.options.outlierPx;
    for (std::size_t i = 0; i < again.size(); ++i) {
      if (again[i] < 0)
        continue;
      const double d =
          (ctx.spots[static_cast<std::size_t>(again[i])].undistorted - reproj[i]).norm();
      if (d > worstD)
        worstD = d, worst = static_cast<int>(i);
    }
    if (worst >= 0 && countMatches(again) > (merged ? 5 : 4)) {
      again[static_cast<std::size_t>(worst)] = -1;
      rejected[static_cast<std::size_t>(worst)] = true;
    }
    if (again == matches)
      break;
    matches = again;
  }
  fit.matches = matches;
  fit.inliers = countMatches(matches);
  {
    std::vector<Eigen::Vector3d> obj;
    std::vector<Eigen::Vector2d> img;
    for (std::size_t i = 0; i < matches.size(); ++i)
      if (matches[i] >= 0) {
        obj.push_back(v.leds[i]);
        img.push_back(ctx.spots[static_cast<std::size_t>(matches[i])].undistorted);
      }
    fit.covariance =
        poseCovariance(ctx.camera.K, obj, img, fit.R, fit.t, ctx.options.minSigmaPx, fit.rms);
  }
  std::ostringstream s;
  s.precision(3);
  if (fit.inliers < minInliers) {
    fit.status = PoseStatus::TooFewLeds;
    s << fit.inliers << " of " << v.leds.size() << " LEDs matched, a pose needs " << minInliers;
  } else if (!(fit.rms <= ctx.options.maxRmsPx) || !fit.covariance.allFinite()) {
    fit.status = PoseStatus::PoorFit;
    s << "RMS residual " << fit.rms << " px over " << fit.inliers << " LEDs (gate "
      << ctx.options.maxRmsPx << " px)";
  } else if (!(fit.t.z() >= ctx.options.minRange)) {
    fit.status = PoseStatus::PoorFit;
    s << "pose at " << fit.t.z() << " m depth, nearer than " << ctx.options.minRange << " m";
  } else {
    fit.status = PoseStatus::Found;
    fit.ok = true;
  }
  fit.reason = s.str();
  return fit;
}

// The best P3P hypothesis of each vehicle, or the first strong one.
struct Hypothesis {
  int hits = 0;
  double ssr = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Matches matches;
};

}  // namespace

LedPoseSolution solveLedPose(const CameraModel& camera, const std::vector<Eigen::Vector3d>& body,
                             const std::vector<Eigen::Vector2d>& undistorted, double minSigmaPx) {
  LedPoseSolution out;
  if (body.size() != undistorted.size() || body.size() < 4) {
    out.reason = std::to_string(body.size()) + " body points and " +
                 std::to_string(undistorted.size()) + " pixels: a pose needs 4 pairs or more";
    return out;
  }
  if (!solveSqpnpLm(camera.K, body, undistorted, out.R, out.t, out.reason))
    return out;
  out.covariance = poseCovariance(camera.K, body, undistorted, out.R, out.t, minSigmaPx, out.rmsPx);
  out.ok = out.covariance.allFinite();
  if (!out.ok)
    out.reason = "the pose covariance is not finite";
  return out;
}

LedTracker::LedTracker(CameraModel camera, std::vector<LedVehicle> vehicles,
                       LedTrackerOptions options, FrameProvider provider)
    : camera_(std::move(camera)),
      patterns_(std::move(vehicles)),
      options_(options),
      provider_(std::move(provider)) {
  if (camera_.width <= 0 || camera_.height <= 0)
    throw std::invalid_argument("LedTracker: the camera has no image size");
  if (patterns_.empty())
    throw std::invalid_argument("LedTracker: no vehicle patterns");
  for (std::size_t v = 0; v < patterns_.size(); ++v) {
    checkLedVehicle(patterns_[v], "LedTracker", "vehicles[" + std::to_string(v) + "].leds");
    names_.push_back(patterns_[v].name);
    const auto& leds = patterns_[v].leds;
    const int n = static_cast<int>(leds.size());
    Pattern p;
    p.minInliers =
        options_.minInliers > 0 ? std::max(4, options_.minInliers) : std::max(4, n / 2 + 1);
    p.minInliers = std::min(p.minInliers, n);
    p.coldMinInliers = options_.coldMinInliers > 0
                           ? std::clamp(options_.coldMinInliers, p.minInliers, n)
                           : std::max(p.minInliers, n - 3);
    // Base triples: well-shaped (area over the longest side squared), greedily chosen so
    // that no two share a pair of LEDs; at most 8.
    struct Candidate {
      double quality;
      std::array<int, 3> ijk;
    };
    std::vector<Candidate> all;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        for (int k = j + 1; k < n; ++k) {
          const Eigen::Vector3d a = leds[static_cast<std::size_t>(i)];
          const Eigen::Vector3d b = leds[static_cast<std::size_t>(j)];
          const Eigen::Vector3d c = leds[static_cast<std::size_t>(k)];
          const double longest =
              std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
          const double area = 0.5 * (b - a).cross(c - a).norm();
          all.push_back({area / longest, {i, j, k}});
        }
    std::stable_sort(all.begin(), all.end(),
                     [](const Candidate& a, const Candidate& b) { return a.quality > b.quality; });
    std::vector<std::vector<bool>> pairUsed(static_cast<std::size_t>(n),
                                            std::vector<bool>(static_cast<std::size_t>(n)));
    for (const Candidate& c : all) {
      if (p.baseTriples.size() >= 8 || c.quality < 0.05)
        break;
      const auto [i, j, k] = c.ijk;
      auto used = [&](int a, int b) {
        return pairUsed[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
      };
      if (used(i, j) || used(i, k) || used(j, k))
        continue;
      for (const auto& [a, b] : {std::pair{i, j}, std::pair{i, k}, std::pair{j, k}})
        pairUsed[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = true;
      p.baseTriples.push_back(c.ijk);
    }
    prepared_.push_back(std::move(p));
  }
  tracks_.resize(patterns_.size());
}

void LedTracker::reset() {
  for (Track& t : tracks_)
    t = Track{};
}

std::optional<PoseFrame> LedTracker::next(std::stop_token stop) {
  if (!provider_ || stop.stop_requested())
    return std::nullopt;
  std::optional<TimedImage> frame = provider_(stop);
  if (!frame || stop.stop_requested())
    return std::nullopt;
  return process(frame->image, frame->time).frame;
}

LedTrackResult LedTracker::process(const Image& image, double time) {
  LedTrackResult result;
  result.frame.time = time;
  result.detection = detectLeds(image, camera_, options_.detector);
  const std::size_t nv = patterns_.size();
  result.matches.resize(nv);
  std::vector<Fit> fits(nv);
  const auto& spots = result.detection.spots;
  const Context ctx{camera_, options_, spots};
  std::vector<bool> available(spots.size(), true);
  std::vector<bool> done(nv, false);

  // A cold-start fit with the gates above and a stricter residual when it rests on few
  // LEDs.
  auto coldFit = [&](std::size_t v, const Matches& m) {
    Fit fit = fitPose(ctx, patterns_[v], prepared_[v].coldMinInliers, m, available);
    const int n = static_cast<int>(patterns_[v].leds.size());
    const double strict = 2.0 / 3.0 * options_.maxRmsPx;
    if (fit.ok && fit.inliers < n - 2 && fit.rms > strict) {
      fit.ok = false;
      fit.status = PoseStatus::PoorFit;
      std::ostringstream s;
      s.precision(3);
      s << "RMS residual " << fit.rms << " px over only " << fit.inliers << " of " << n
        << " LEDs (gate " << strict << " px)";
      fit.reason = s.str();
    }
    return fit;
  };
  auto take = [&](std::size_t v, Fit&& fit, bool tracked) {
    for (int s : fit.matches)
      if (s >= 0)
        available[static_cast<std::size_t>(s)] = false;
    result.matches[v].tracked = tracked;
    fits[v] = std::move(fit);
    done[v] = true;
  };

  const bool usable = result.detection.status == PoseStatus::Found;
  if (usable && spots.size() >= 4) {
    // 1. Tracking: prediction, window matching, fit.
    for (std::size_t v = 0; v < nv; ++v) {
      Track& tr = tracks_[v];
      if (!tr.active)
        continue;
      const double dt = time - tr.time;
      Eigen::Matrix3d R = tr.R;
      Eigen::Vector3d t = tr.t;
      if (tr.hasVelocity && dt > 0) {
        R = so3::exp(tr.omega * dt) * tr.R;
        t = tr.t + tr.velocity * dt;
      }
      const Matches m = matchNearest(ctx, patterns_[v].leds, R, t, options_.windowPx, available);
      if (countMatches(m) < prepared_[v].minInliers)
        continue;
      Fit fit = fitPose(ctx, patterns_[v], prepared_[v].minInliers, m, available);
      if (fit.ok)
        take(v, std::move(fit), true);
    }

    // 2. Cold start for the others: P3P hypotheses, vote, greedy assignment.
    std::vector<bool> noEarlyExit(nv, false);
    for (int guard = 0; guard < static_cast<int>(4 * nv + 4); ++guard) {
      std::vector<std::size_t> pending;
      for (std::size_t v = 0; v < nv; ++v)
        if (!done[v])
          pending.push_back(v);
      std::vector<int> free;
      for (std::size_t s = 0; s < spots.size(); ++s)
        if (available[s])
          free.push_back(static_cast<int>(s));
      if (pending.empty())
        break;
      if (free.size() < 4) {
        for (std::size_t v : pending) {
          fits[v].status = free.empty() ? PoseStatus::NoVehicle : PoseStatus::TooFewLeds;
          fits[v].reason = std::to_string(free.size()) + " unclaimed spots, a pose needs " +
                           std::to_string(prepared_[v].minInliers);
          done[v] = true;
        }
        break;
      }
      bool starved = false;
      for (std::size_t v : pending)
        if (static_cast<int>(free.size()) < prepared_[v].coldMinInliers) {
          fits[v].status = PoseStatus::TooFewLeds;
          fits[v].reason = std::to_string(free.size()) + " unclaimed spots, a pose needs " +
                           std::to_string(prepared_[v].coldMinInliers) + " LEDs";
          done[v] = true;
          starved = true;
        }
      if (starved)
        continue;
      // Bearings of the free spots.
      const Eigen::Matrix3d Kinv = camera_.K.inverse();
      std::vector<Eigen::Vector3d> bearing(spots.size());
      for (int s : free)
        bearing[static_cast<std::size_t>(s)] =
            (Kinv * spots[static_cast<std::size_t>(s)].undistorted.homogeneous()).normalized();
      std::vector<Hypothesis> best(nv);
      int strong = -1;
      const double hit2 = options_.hitPx * options_.hitPx;
      const int nf = static_cast<int>(free.size());
      std::array<Eigen::Matrix3d, 4> Rs;
      std::array<Eigen::Vector3d, 4> ts;
      // Unordered spot triples by increasing largest index, each in its six orders.
      for (int c = 2; c < nf && strong < 0; ++c)
        for (int b = 1; b < c && strong < 0; ++b)
          for (int a = 0; a < b && strong < 0; ++a) {
            const std::array<int, 3> tri{free[static_cast<std::size_t>(a)],
                                         free[static_cast<std::size_t>(b)],
                                         free[static_cast<std::size_t>(c)]};
            static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                                  {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
            for (const auto& ord : kOrders) {
              const std::array<Eigen::Vector3d, 3> f{
                  bearing[static_cast<std::size_t>(tri[static_cast<std::size_t>(ord[0])])],
                  bearing[static_cast<std::size_t>(tri[static_cast<std::size_t>(ord[1])])],
                  bearing[static_cast<std::size_t>(tri[static_cast<std::size_t>(ord[2])])]};
              for (std::size_t v : pending) {
                const auto& leds = patterns_[v].leds;
                const int n = static_cast<int>(leds.size());
                const int strongHits = std::max(prepared_[v].coldMinInliers, n - 1);
                Hypothesis& h = best[v];
                for (const auto& base : prepared_[v].baseTriples) {
                  const std::array<Eigen::Vector3d, 3> X{leds[static_cast<std::size_t>(base[0])],
                                                         leds[static_cast<std::size_t>(base[1])],
                                                         leds[static_cast<std::size_t>(base[2])]};
                  const int ns = solveP3P(X, f, Rs, ts);
                  for (int k = 0; k < ns; ++k) {
                    const Eigen::Matrix3d& R = Rs[static_cast<std::size_t>(k)];
                    const Eigen::Vector3d& t = ts[static_cast<std::size_t>(k)];
                    if (t.z() < options_.minRange)
                      continue;
                    // Reproject the pattern; a hit is a free spot within hitPx.
                    int hits = 0;
                    double ssr = 0.0;
                    std::uint32_t usedMask = 0;
                    Matches m(static_cast<std::size_t>(n), -1);
                    for (int i = 0; i < n; ++i) {
                      if (hits + (n - i) < h.hits)
                        break;
                      const Eigen::Vector3d p = R * leds[static_cast<std::size_t>(i)] + t;
                      if (p.z() <= 1e-6)
                        continue;
                      const Eigen::Vector2d u = pinhole(camera_.K, p);
                      int bestSpot = -1;
                      double bestD2 = hit2;
                      for (int q = 0; q < nf; ++q) {
                        if (usedMask >> q & 1u)
                          continue;
                        const double d2 =
                            (spots[static_cast<std::size_t>(free[static_cast<std::size_t>(q)])]
                                 .undistorted -
                             u)
                                .squaredNorm();
                        if (d2 <= bestD2)
                          bestD2 = d2, bestSpot = q;
                      }
                      if (bestSpot >= 0) {
                        ++hits;
                        ssr += bestD2;
                        usedMask |= 1u << bestSpot;
                        m[static_cast<std::size_t>(i)] = free[static_cast<std::size_t>(bestSpot)];
                      }
                    }
                    if (hits > h.hits || (hits == h.hits && ssr < h.ssr)) {
                      h.hits = hits;
                      h.ssr = ssr;
                      h.R = R;
                      h.t = t;
                      h.matches = std::move(m);
                      if (!noEarlyExit[v] && hits >= strongHits && ssr <= hits * 0.25 * hit2)
                        strong = static_cast<int>(v);
                    }
                  }
                  if (strong >= 0)
                    break;
                }
                if (strong >= 0)
                  break;
              }
              if (strong >= 0)
                break;
            }
          }
      if (strong >= 0) {
        const auto v = static_cast<std::size_t>(strong);
        Fit fit = coldFit(v, best[v].matches);
        if (fit.ok)
          take(v, std::move(fit), false);
        else
          noEarlyExit[v] = true;  // search this vehicle exhaustively next time
        continue;
      }
      // Exhaustive: refine every vehicle's best hypothesis, most inliers first (ties: the
      // lowest RMS); a vehicle whose spots another took is searched again.
      struct Ranked {
        std::size_t v;
        Fit fit;
      };
      std::vector<Ranked> ranked;
      for (std::size_t v : pending) {
        const Hypothesis& h = best[v];
        Fit fit;
        if (h.hits < prepared_[v].coldMinInliers) {
          fit.status = PoseStatus::NoVehicle;
          fit.reason = "no match of the pattern (at best " + std::to_string(h.hits) + " of " +
                       std::to_string(patterns_[v].leds.size()) + " LEDs, a pose needs " +
                       std::to_string(prepared_[v].coldMinInliers) + ")";
        } else {
          fit = coldFit(v, h.matches);
        }
        ranked.push_back({v, std::move(fit)});
      }
      std::stable_sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) {
        if (a.fit.ok != b.fit.ok)
          return a.fit.ok;
        if (a.fit.inliers != b.fit.inliers)
          return a.fit.inliers > b.fit.inliers;
        return a.fit.rms < b.fit.rms;
      });
      bool conflict = false;
      for (Ranked& r : ranked) {
        if (!r.fit.ok) {
          fits[r.v] = std::move(r.fit);
          done[r.v] = true;
          continue;
        }
        const bool clash = std::any_of(r.fit.matches.begin(), r.fit.matches.end(), [&](int s) {
          return s >= 0 && !available[static_cast<std::size_t>(s)];
        });
        if (clash) {
          conflict = true;  // searched again among the spots left
          noEarlyExit[r.v] = true;
          continue;
        }
        take(r.v, std::move(r.fit), false);
      }
      if (!conflict)
        break;
    }
  }

  // 3. The estimates; the tracks follow the found vehicles.
  for (std::size_t v = 0; v < nv; ++v) {
    PoseEstimate e;
    e.vehicle = patterns_[v].name;
    e.time = time;
    Track& tr = tracks_[v];
    if (!usable) {
      e.status = result.detection.status;
      e.reason = result.detection.reason;
    } else if (spots.size() < 4) {
      e.status = spots.empty() ? PoseStatus::NoVehicle : PoseStatus::TooFewLeds;
      e.reason = spots.empty() ? std::string("no spots in the frame")
                               : std::to_string(spots.size()) +
                                     " spots in the frame, a pose needs 4 LEDs or more";
    } else if (!fits[v].ok) {
      e.status = fits[v].status;
      e.reason = fits[v].reason.empty() ? std::string(toString(fits[v].status)) : fits[v].reason;
      e.inliers = fits[v].inliers;
      e.rmsPx = fits[v].rms;
    } else {
      const Fit& f = fits[v];
      e.status = PoseStatus::Found;
      e.R = f.R;
      e.t = f.t;
      e.covariance = f.covariance;
      e.inliers = f.inliers;
      e.rmsPx = f.rms;
      result.matches[v].spotOfLed = f.matches;
      result.matches[v].reprojected = projectLeds(camera_, patterns_[v].leds, {f.R, f.t});
      const double dt = time - tr.time;
      if (tr.active && dt > 0) {
        tr.omega = so3::log(f.R * tr.R.transpose()) / dt;
        tr.velocity = (f.t - tr.t) / dt;
        tr.hasVelocity = true;
      } else {
        tr.hasVelocity = false;
      }
      tr.active = true;
      tr.time = time;
      tr.R = f.R;
      tr.t = f.t;
    }
    if (!e.found())
      tr = Track{};
    if (result.matches[v].spotOfLed.empty())
      result.matches[v].spotOfLed.assign(patterns_[v].leds.size(), -1);
    result.frame.poses.push_back(std::move(e));
  }
  return result;
}

}  // namespace cubeplan::testbed
