#include "testbed/led_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>
#include <stdexcept>

namespace cubeplan::testbed {

namespace {

// Uniform [0, 1) from 53 random bits, the same on every platform (std's distributions
// are not specified bit for bit).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// A standard normal deviate by Box–Muller from uniform01 (platform-independent).
double normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// The pixel noise: 4096 equiprobable quantiles of the standard normal, indexed by 12
// random bits (five per 64-bit draw). A full frame of noise costs about a millisecond
// instead of the tens a per-pixel Box–Muller would; the quantised tails (|z| ≤ 3.5) do
// not matter for 8-bit pixels.
const std::array<float, 4096>& normalQuantiles() {
  static const std::array<float, 4096> table = [] {
    std::array<float, 4096> t{};
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(t.size());
      double lo = -10.0, hi = 10.0;  // bisection on Φ(x) = p
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
      }
      t[i] = static_cast<float>(0.5 * (lo + hi));
    }
    return t;
  }();
  return table;
}

// Adds a Gaussian spot (σ px, `peak` DN at its centre) integrated over each pixel's area.
void drawSpot(std::vector<float>& buffer, int width, int height, const Eigen::Vector2d& c,
              double sigma, double peak) {
  const int r = static_cast<int>(std::ceil(4.5 * sigma)) + 1;
  const int x0 = std::max(0, static_cast<int>(std::floor(c.x())) - r);
  const int x1 = std::min(width - 1, static_cast<int>(std::floor(c.x())) + r);
  const int y0 = std::max(0, static_cast<int>(std::floor(c.y())) - r);
  const int y1 = std::min(height - 1, static_cast<int>(std::floor(c.y())) + r);
  if (x0 > x1 || y0 > y1)
    return;
  // ∫ over a pixel of exp(−d²/2σ²) per axis, normalised to 1 at the centre of a wide spot.
  const double k = std::sqrt(2.0 * std::numbers::pi) * sigma;
  auto axis = [&](int lo, int hi, double centre) {
    std::vector<double> g(static_cast<std::size_t>(hi - lo + 1));
    for (int i = lo; i <= hi; ++i) {
      const double a = (i - 0.5 - centre) / (sigma * std::numbers::sqrt2);
      const double b = (i + 0.5 - centre) / (sigma * std::numbers::sqrt2);
      g[static_cast<std::size_t>(i - lo)] = k * 0.5 * (std::erf(b) - std::erf(a));
    }
    return g;
  };
  const std::vector<double> gx = axis(x0, x1, c.x());
  const std::vector<double> gy = axis(y0, y1, c.y());
  for (int y = y0; y <= y1; ++y) {
    float* row = buffer.data() + static_cast<std::size_t>(y) * width;
    const double wy = peak * gy[static_cast<std::size_t>(y - y0)];
    for (int x = x0; x <= x1; ++x)
      row[x] += static_cast<float>(wy * gx[static_cast<std::size_t>(x - x0)]);
  }
}

}  // namespace

std::vector<Eigen::Vector2d> projectLeds(const CameraModel& camera,
                                         const std::vector<Eigen::Vector3d>& points,
                                         const CameraPose& pose) {
  std::vector<Eigen::Vector2d> out(
      points.size(), Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<cv::Point3d> front;
  std::vector<std::size_t> which;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = pose.R * points[i] + pose.t;
    if (p.z() > 1e-6) {
      front.emplace_back(p.x(), p.y(), p.z());
      which.push_back(i);
    }
  }
  if (front.empty())
    return out;
  const cv::Matx33d K(camera.K(0, 0), camera.K(0, 1), camera.K(0, 2), camera.K(1, 0),
                      camera.K(1, 1), camera.K(1, 2), camera.K(2, 0), camera.K(2, 1),
                      camera.K(2, 2));
  std::vector<cv::Point2d> image;
  cv::projectPoints(front, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, camera.distortion, image);
  for (std::size_t j = 0; j < which.size(); ++j)
    out[which[j]] = Eigen::Vector2d(image[j].x, image[j].y);
  return out;
}

LedRendering renderLeds(const CameraModel& camera, const std::vector<LedVehicle>& vehicles,
                        const std::vector<CameraPose>& poses, const LedRenderOptions& o) {
  if (camera.width <= 0 || camera.height <= 0)
    throw std::invalid_argument("renderLeds: the camera has no image size");
  if (vehicles.size() != poses.size())
    throw std::invalid_argument("renderLeds: one pose per vehicle expected");
  const int w = camera.width, h = camera.height;
  std::mt19937_64 rng(o.seed);
  LedRendering out;
  std::vector<float> buffer(static_cast<std::size_t>(w) * h, static_cast<float>(o.background));
  for (std::size_t v = 0; v < vehicles.size(); ++v) {
    const std::vector<Eigen::Vector2d> px = projectLeds(camera, vehicles[v].leds, poses[v]);
    std::vector<RenderedLed> leds(px.size());
    for (std::size_t i = 0; i < px.size(); ++i) {
      RenderedLed& l = leds[i];
      l.vehicle = static_cast<int>(v);
      l.led = static_cast<int>(i);
      l.inFront = std::isfinite(px[i].x());
      l.projected = px[i];
      l.occluded = std::find(o.occluded.begin(), o.occluded.end(),
                             std::pair<int, int>(static_cast<int>(v), static_cast<int>(i))) !=
                   o.occluded.end();
    }
    // Random occlusions among the LEDs that would otherwise be seen.
    for (int k = 0; k < o.randomOccluded; ++k) {
      std::vector<std::size_t> candidates;
      for (std::size_t i = 0; i < leds.size(); ++i)
        if (leds[i].inFront && !leds[i].occluded)
          candidates.push_back(i);
      if (candidates.empty())
        break;
      const auto pick = static_cast<std::size_t>(uniform01(rng) * candidates.size());
      leds[candidates[std::min(pick, candidates.size() - 1)]].occluded = true;
    }
    for (RenderedLed& l : leds) {
      const double jx = o.centreJitter > 0 ? o.centreJitter * normal(rng) : 0.0;
      const double jy = o.centreJitter > 0 ? o.centreJitter * normal(rng) : 0.0;
      if (!l.inFront)
        continue;
      l.centre = l.projected + Eigen::Vector2d(jx, jy);
      l.visible = !l.occluded && l.centre.x() >= -0.5 && l.centre.y() >= -0.5 &&
                  l.centre.x() <= w - 0.5 && l.centre.y() <= h - 0.5;
      if (l.visible)
        drawSpot(buffer, w, h, l.centre, o.spotSigma, o.spotPeak);
    }
    out.leds.insert(out.leds.end(), leds.begin(), leds.end());
  }
  // Spurious blobs: anywhere at least 4 px inside the image, somewhat dimmer or larger.
  for (int k = 0; k < o.spuriousBlobs; ++k) {
    const Eigen::Vector2d c(4.0 + uniform01(rng) * (w - 9.0), 4.0 + uniform01(rng) * (h - 9.0));
    const double sigma = o.spotSigma * (0.8 + 0.6 * uniform01(rng));
    const double peak = o.spotPeak * (0.5 + 0.5 * uniform01(rng));
    drawSpot(buffer, w, h, c, sigma, peak);
    out.spurious.push_back(c);
  }
  // Noise, rounding and clipping.
  const auto& z = normalQuantiles();
  out.image.width = w;
  out.image.height = h;
  out.image.channels = 1;
  out.image.pixels.resize(buffer.size());
  const auto noise = static_cast<float>(o.pixelNoise);
  std::uint64_t bits = 0;
  int left = 0;
  for (std::size_t i = 0; i < buffer.size(); ++i) {
    float value = buffer[i];
    if (noise > 0.0f) {
      if (left == 0) {
        bits = rng();
        left = 5;
      }
      value += noise * z[bits & 0xfffu];
      bits >>= 12;
      --left;
    }
    out.image.pixels[i] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
  }
  return out;
}

}  // namespace cubeplan::testbed
