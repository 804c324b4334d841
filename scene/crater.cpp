#include "scene/crater.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "planner/errors.hpp"

namespace cubeplan::scene {

namespace {

using planner::InvalidInput;

void validate(const CraterParameters& p) {
  planner::requirePositive(p.size, "crater.size");
  if (p.cells < 1 || p.cells > 2000) {
    throw InvalidInput("crater.cells",
                       "must be between 1 and 2000, got " + std::to_string(p.cells));
  }
  planner::requirePositive(p.radius, "crater.radius");
  if (!(p.radius < 0.5 * p.size)) {
    throw InvalidInput("crater.radius", "must be less than half the patch size");
  }
  planner::requireNonNegative(p.depth, "crater.depth");
  planner::requireNonNegative(p.rimHeight, "crater.rim_height");
  planner::requireNonNegative(p.roughness, "crater.roughness");
  planner::requirePositive(p.roughnessWavelength, "crater.roughness_wavelength");
  if (p.boulders < 0 || p.boulders > 1000) {
    throw InvalidInput("crater.boulders",
                       "must be between 0 and 1000, got " + std::to_string(p.boulders));
  }
  planner::requirePositive(p.boulderRadiusMin, "crater.boulder_radius_min");
  planner::requirePositive(p.boulderRadiusMax, "crater.boulder_radius_max");
  if (p.boulderRadiusMax < p.boulderRadiusMin) {
    throw InvalidInput("crater.boulder_radius_max", "must not be below boulder_radius_min");
  }
  planner::requireNonNegative(p.boulderKeepOut, "crater.boulder_keep_out");
}

// SplitMix64: a tiny, fully specified generator (std distributions are not portable).
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform in [0, 1) from the top 53 bits.
double unit(std::uint64_t h) {
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// Lattice value in [−1, 1] at integer (i, j) for octave `octave`.
double lattice(std::uint64_t seed, long long i, long long j, int octave) {
  std::uint64_t h = mix(seed ^ 0x5bd1e995ULL);
  h = mix(h ^ static_cast<std::uint64_t>(i));
  h = mix(h ^ static_cast<std::uint64_t>(j));
  h = mix(h ^ static_cast<std::uint64_t>(octave));
  return 2.0 * unit(h) - 1.0;
}

double smoothstep(double t) {
  return t * t * (3.0 - 2.0 * t);
}

double valueNoise(std::uint64_t seed, double x, double y, double spacing, int octave) {
  const double u = x / spacing;
  const double v = y / spacing;
  const double fu = std::floor(u);
  const double fv = std::floor(v);
  const auto i = static_cast<long long>(fu);
  const auto j = static_cast<long long>(fv);
  const double su = smoothstep(u - fu);
  const double sv = smoothstep(v - fv);
  const double a = lattice(seed, i, j, octave);
  const double b = lattice(seed, i + 1, j, octave);
  const double c = lattice(seed, i, j + 1, octave);
  const double d = lattice(seed, i + 1, j + 1, octave);
  return (a + (b - a) * su) + ((c + (d - c) * su) - (a + (b - a) * su)) * sv;
}

struct Boulder {
  double x, y, radius, height;
};

std::vector<Boulder> placeBoulders(const CraterParameters& p) {
  std::vector<Boulder> out;
  std::uint64_t state = mix(p.seed ^ 0xb0a1de25ULL);
  const double half = 0.5 * p.size - p.boulderRadiusMax;
  int attempts = 0;
  while (static_cast<int>(out.size()) < p.boulders && attempts < 100 * (p.boulders + 1)) {
    ++attempts;
    state = mix(state);
    const double x = (2.0 * unit(state) - 1.0) * half;
    state = mix(state);
    const double y = (2.0 * unit(state) - 1.0) * half;
    state = mix(state);
    const double r = p.boulderRadiusMin + (p.boulderRadiusMax - p.boulderRadiusMin) * unit(state);
    if (x * x + y * y < p.boulderKeepOut * p.boulderKeepOut) {
      continue;
    }
    out.push_back({x, y, r, 0.6 * r});
  }
  return out;
}

double height(const CraterParameters& p, const std::vector<Boulder>& boulders, double x, double y) {
  const double r2 = x * x + y * y;
  const double R2 = p.radius * p.radius;
  double z;
  if (r2 <= R2) {
    z = (p.depth + p.rimHeight) * (r2 / R2) - p.depth;
  } else {
    const double q = p.radius / std::sqrt(r2);
    z = p.rimHeight * q * q * q;
  }
  z += p.roughness * (0.667 * valueNoise(p.seed, x, y, p.roughnessWavelength, 0) +
                      0.333 * valueNoise(p.seed, x, y, 0.5 * p.roughnessWavelength, 1));
  for (const Boulder& b : boulders) {
    const double dx = x - b.x;
    const double dy = y - b.y;
    const double s = 1.0 - (dx * dx + dy * dy) / (b.radius * b.radius);
    if (s > 0.0) {
      z += b.height * std::sqrt(s);
    }
  }
  return z;
}

}  // namespace

double craterHeight(const CraterParameters& parameters, double x, double y) {
  validate(parameters);
  return height(parameters, placeBoulders(parameters), x, y);
}

TriangleMesh makeCraterMesh(const CraterParameters& p) {
  validate(p);
  const std::vector<Boulder> boulders = placeBoulders(p);
  const int n = p.cells;
  const double step = p.size / n;
  const double half = 0.5 * p.size;
  TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>((n + 1) * (n + 1)));
  for (int j = 0; j <= n; ++j) {
    const double y = j == n ? half : -half + j * step;
    for (int i = 0; i <= n; ++i) {
      const double x = i == n ? half : -half + i * step;
      mesh.vertices.emplace_back(x, y, height(p, boulders, x, y));
    }
  }
  mesh.triangles.reserve(static_cast<std::size_t>(2 * n * n));
  const auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j);
      const int b = id(i + 1, j);
      const int c = id(i + 1, j + 1);
      const int d = id(i, j + 1);
      // Alternate the diagonal in a checkerboard so the mesh has no preferred direction.
      if ((i + j) % 2 == 0) {
        mesh.triangles.emplace_back(a, b, c);
        mesh.triangles.emplace_back(a, c, d);
      } else {
        mesh.triangles.emplace_back(a, b, d);
        mesh.triangles.emplace_back(b, c, d);
      }
    }
  }
  return mesh;
}

TriangleMesh makeCraterBodyMesh(const CraterBodyParameters& b) {
  const CraterParameters& p = b.crater;
  validate(p);
  const double half = 0.5 * p.size;
  if (!(b.halfWidth > half) || !std::isfinite(b.halfWidth)) {
    throw InvalidInput("crater_body.half_width", "must be finite and exceed half the patch size");
  }
  planner::requirePositive(b.depth, "crater_body.depth");
  if (!(b.growth > 1.0) || !std::isfinite(b.growth)) {
    throw InvalidInput("crater_body.growth", "must be finite and greater than 1");
  }
  planner::requirePositive(b.curvature, "crater_body.curvature");
  const std::vector<Boulder> boulders = placeBoulders(p);
  // Grid coordinates: the patch's own (as makeCraterMesh), then geometrically graded.
  const int n = p.cells;
  const double step = p.size / n;
  std::vector<double> outer;
  for (double s = step * b.growth, x = half + s;; s *= b.growth, x += s) {
    if (x >= b.halfWidth - 0.5 * s) {
      outer.push_back(b.halfWidth);
      break;
    }
    outer.push_back(x);
  }
  std::vector<double> xs;
  for (auto it = outer.rbegin(); it != outer.rend(); ++it) {
    xs.push_back(-*it);
  }
  for (int i = 0; i <= n; ++i) {
    xs.push_back(i == n ? half : -half + i * step);
  }
  xs.insert(xs.end(), outer.begin(), outer.end());
  const int g = static_cast<int>(xs.size()) - 1;  // cells per side
  TriangleMesh mesh;
  const auto id = [g](int i, int j) { return j * (g + 1) + i; };
  for (int j = 0; j <= g; ++j) {
    for (int i = 0; i <= g; ++i) {
      const double x = xs[static_cast<std::size_t>(i)], y = xs[static_cast<std::size_t>(j)];
      const double d = std::max(0.0, std::max(std::abs(x), std::abs(y)) - half);
      mesh.vertices.emplace_back(x, y, height(p, boulders, x, y) - d * d / (2.0 * b.curvature));
    }
  }
  const int offset = static_cast<int>(xs.size()) - 1 - static_cast<int>(outer.size()) - n;
  for (int j = 0; j < g; ++j) {
    for (int i = 0; i < g; ++i) {
      const int a = id(i, j), bb = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      // The same checkerboard of diagonals as makeCraterMesh inside the patch.
      if ((i - offset + j - offset) % 2 == 0) {
        mesh.triangles.emplace_back(a, bb, c);
        mesh.triangles.emplace_back(a, c, d);
      } else {
        mesh.triangles.emplace_back(a, bb, d);
        mesh.triangles.emplace_back(bb, c, d);
      }
    }
  }
  // The top's border, counter-clockwise seen from above, and the bottom ring below it.
  std::vector<int> ring;
  for (int i = 0; i < g; ++i)
    ring.push_back(id(i, 0));
  for (int j = 0; j < g; ++j)
    ring.push_back(id(g, j));
  for (int i = g; i > 0; --i)
    ring.push_back(id(i, g));
  for (int j = g; j > 0; --j)
    ring.push_back(id(0, j));
  const int bottom0 = static_cast<int>(mesh.vertices.size());
  for (int v : ring) {
    const Eigen::Vector3d& top = mesh.vertices[static_cast<std::size_t>(v)];
    mesh.vertices.emplace_back(top.x(), top.y(), -b.depth);
  }
  const int center = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.0, 0.0, -b.depth);
  const int r = static_cast<int>(ring.size());
  for (int k = 0; k < r; ++k) {
    const int k1 = (k + 1) % r;
    const int p0 = ring[static_cast<std::size_t>(k)], p1 = ring[static_cast<std::size_t>(k1)];
    const int b0 = bottom0 + k, b1 = bottom0 + k1;
    mesh.triangles.emplace_back(p0, b0, b1);
    mesh.triangles.emplace_back(p0, b1, p1);
    mesh.triangles.emplace_back(center, b1, b0);
  }
  return mesh;
}

}  // namespace cubeplan::scene
