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

}  // namespace cubeplan::scene
