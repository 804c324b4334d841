#include "planner/polyhedron_gravity.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <mutex>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::uint64_t directedKey(int i, int j) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
         static_cast<std::uint32_t>(j);
}

// Block key: 21 bits per block coordinate (±2²⁰ blocks of 8 nodes on each axis).
std::uint64_t blockKey(long long bx, long long by, long long bz) {
  constexpr long long kOffset = 1LL << 20;
  const auto u = [](long long v) {
    return static_cast<std::uint64_t>(v + kOffset) & ((1ULL << 21) - 1);
  };
  return u(bx) | (u(by) << 21) | (u(bz) << 42);
}

long long floorDiv(long long a, long long b) {
  const long long q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

// Cubic Hermite basis on [0, 1] and its derivatives with respect to x (t = (x − x₀)/h):
// out[c][0][k] is the k-th derivative of the value basis of end c (P₀ = 2t³ − 3t² + 1,
// P₁ = 3t² − 2t³), out[c][1][k] that of its slope basis (h(t³ − 2t² + t), h(t³ − t²)).
void hermite(double t, double h, double out[2][2][3]) {
  const double t2 = t * t, t3 = t2 * t, ih = 1.0 / h, ih2 = ih * ih;
  out[0][0][0] = 2.0 * t3 - 3.0 * t2 + 1.0;
  out[0][0][1] = (6.0 * t2 - 6.0 * t) * ih;
  out[0][0][2] = (12.0 * t - 6.0) * ih2;
  out[1][0][0] = -2.0 * t3 + 3.0 * t2;
  out[1][0][1] = (-6.0 * t2 + 6.0 * t) * ih;
  out[1][0][2] = (-12.0 * t + 6.0) * ih2;
  out[0][1][0] = h * (t3 - 2.0 * t2 + t);
  out[0][1][1] = 3.0 * t2 - 4.0 * t + 1.0;
  out[0][1][2] = (6.0 * t - 4.0) * ih;
  out[1][1][0] = h * (t3 - t2);
  out[1][1][1] = 3.0 * t2 - 2.0 * t;
  out[1][1][2] = (6.0 * t - 2.0) * ih;
}

// A point is on an edge when the sum of its distances to the edge's ends exceeds the
// edge's length e by at most this fraction of it: about 25 rounding units of e. A point d
// off the edge's midpoint exceeds it by 2d²/e (d = 1e-6 e: 2e-12 e).
constexpr double kOnEdge = 1e-14;

// Derivative orders (x, y, z) of the interpolant that smooth() needs: value, gradient,
// Hessian.
constexpr int kOrders[10][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 0},
                                {0, 2, 0}, {0, 0, 2}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}};

}  // namespace

PolyhedronGravity::PolyhedronGravity(std::vector<Vector3d> vertices,
                                     std::vector<Eigen::Vector3i> triangles, double density,
                                     double gm, double cacheSpacing, const std::string& field)
    : vertices_(std::move(vertices)), spacing_(cacheSpacing) {
  requirePositive(cacheSpacing, "cache_spacing");
  if (gm != 0.0) {
    requirePositive(gm, "environment.gm");
  } else {
    requirePositive(density, "environment.density");
  }
  if (triangles.size() < 4 || vertices_.size() < 4) {
    throw InvalidInput(field, "a polyhedron needs at least 4 vertices and 4 triangles");
  }
  if (vertices_.size() > 0x7fffffffu) {
    throw InvalidInput(field, "too many vertices");
  }
  for (const Vector3d& v : vertices_) {
    if (!v.allFinite()) {
      throw InvalidInput(field, "has a vertex with a non-finite coordinate");
    }
  }
  const int nv = static_cast<int>(vertices_.size());
  // Volume by the divergence theorem (relative to the first vertex, for accuracy).
  const Vector3d o = vertices_[0];
  double volume = 0.0;
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) {
        throw InvalidInput(field, "a triangle indexes a vertex that does not exist");
      }
    }
    volume += (vertices_[t[0]] - o).dot((vertices_[t[1]] - o).cross(vertices_[t[2]] - o)) / 6.0;
  }
  const bool flip = volume < 0.0;
  faces_.reserve(triangles.size());
  std::unordered_map<std::uint64_t, int> directed;  // (i → j) → face
  directed.reserve(3 * triangles.size());
  for (const Eigen::Vector3i& t : triangles) {
    const int a = t[0], b = flip ? t[2] : t[1], c = flip ? t[1] : t[2];
    const Vector3d& A = vertices_[a];
    const Vector3d& B = vertices_[b];
    const Vector3d& C = vertices_[c];
    const Vector3d cr = (B - A).cross(C - A);
    const double longest =
        std::max({(B - A).squaredNorm(), (C - B).squaredNorm(), (A - C).squaredNorm()});
    if (a == b || b == c || a == c || !(cr.norm() > 1e-12 * longest)) {
      throw InvalidInput(field, "has a degenerate triangle (vertices " + std::to_string(a) + ", " +
                                    std::to_string(b) + ", " + std::to_string(c) +
                                    "); the polyhedron gravity needs proper facets");
    }
    const int f = static_cast<int>(faces_.size());
    faces_.push_back({a, b, c, cr.normalized()});
    for (const auto& [i, j] : {std::pair{a, b}, {b, c}, {c, a}}) {
      if (!directed.emplace(directedKey(i, j), f).second) {
        throw InvalidInput(field, "is not a consistently oriented closed surface: the edge " +
                                      std::to_string(i) + "–" + std::to_string(j) +
                                      " runs the same way in two triangles (a flipped triangle "
                                      "or a non-manifold edge); the polyhedron gravity needs "
                                      "outward normals");
      }
    }
  }
  int open = 0;
  for (const auto& [key, f] : directed) {
    const int i = static_cast<int>(key >> 32), j = static_cast<int>(key & 0xffffffffu);
    if (directed.find(directedKey(j, i)) == directed.end()) {
      ++open;
    }
  }
  if (open > 0) {
    throw InvalidInput(field, "is not a closed surface (" + std::to_string(open) +
                                  " boundary edges); the polyhedron gravity needs a closed, "
                                  "watertight mesh");
  }
  Eigen::AlignedBox3d box;
  for (const Vector3d& v : vertices_) {
    box.extend(v);
  }
  volume_ = std::abs(volume);
  if (!(volume_ > 1e-9 * box.sizes().prod())) {
    throw InvalidInput(field, "encloses no volume");
  }
  Vector3d moment = Vector3d::Zero();
  for (const Face& f : faces_) {
    const Vector3d a = vertices_[f.a] - o, b = vertices_[f.b] - o, c = vertices_[f.c] - o;
    moment += a.dot(b.cross(c)) / 6.0 * (a + b + c) / 4.0;
  }
  centroid_ = o + moment / volume_;
  gRho_ = gm != 0.0 ? gm / volume_ : kGravitationalConstant * density;
  // Edges: E_e = Σ over its two faces of n_f ν_fᵀ, ν_f = t × n_f the outward edge normal.
  edges_.reserve(directed.size() / 2);
  std::unordered_map<std::uint64_t, std::size_t> edgeIndex;
  edgeIndex.reserve(directed.size() / 2);
  for (const Face& f : faces_) {
    for (const auto& [i, j] : {std::pair{f.a, f.b}, {f.b, f.c}, {f.c, f.a}}) {
      const Vector3d d = vertices_[j] - vertices_[i];
      const Vector3d nu = d.normalized().cross(f.n);
      const std::uint64_t key = directedKey(std::min(i, j), std::max(i, j));
      auto [it, inserted] = edgeIndex.emplace(key, edges_.size());
      if (inserted) {
        edges_.push_back({std::min(i, j), std::max(i, j), d.norm(), Matrix3d::Zero()});
      }
      edges_[it->second].E += f.n * nu.transpose();
    }
  }
}

PolyhedronGravity::~PolyhedronGravity() = default;

template <bool kFull>
void PolyhedronGravity::sums(const Vector3d& x, GravitySample& out) const {
  thread_local std::vector<Vector3d> r;
  thread_local std::vector<double> rn;
  const std::size_t nv = vertices_.size();
  r.resize(nv);
  rn.resize(nv);
  for (std::size_t k = 0; k < nv; ++k) {
    r[k] = vertices_[k] - x;
    rn[k] = r[k].norm();
  }
  Vector3d acc = Vector3d::Zero();
  Matrix3d grad = Matrix3d::Zero();
  double pot = 0.0, omegaSum = 0.0;
  bool onEdge = false;
  for (const Edge& e : edges_) {
    const double s = rn[e.i] + rn[e.j];
    if (!(s - e.length > kOnEdge * e.length)) {
      // x on the edge (within rounding): E r = 0 there (E's columns are normal to the
      // edge), so the edge adds nothing to a or U in the limit, and L → ∞ makes ∇a unbounded.
      onEdge = true;
      continue;
    }
    const double L = std::log((s + e.length) / (s - e.length));
    const Vector3d Er = e.E * r[e.i];
    acc -= L * Er;
    if constexpr (kFull) {
      grad += L * e.E;
      pot += L * r[e.i].dot(Er);
    }
  }
  for (const Face& f : faces_) {
    const Vector3d& r1 = r[f.a];
    const Vector3d& r2 = r[f.b];
    const Vector3d& r3 = r[f.c];
    const double l1 = rn[f.a], l2 = rn[f.b], l3 = rn[f.c];
    const double num = r1.dot(r2.cross(r3));
    const double den = l1 * l2 * l3 + l1 * r2.dot(r3) + l2 * r3.dot(r1) + l3 * r1.dot(r2);
    const double omega = 2.0 * std::atan2(num, den);
    const double nr = f.n.dot(r1);
    acc += (omega * nr) * f.n;
    if constexpr (kFull) {
      grad -= omega * (f.n * f.n.transpose());
      pot -= omega * nr * nr;
      omegaSum += omega;
    }
  }
  out.acceleration = gRho_ * acc;
  if constexpr (kFull) {
    out.potential = 0.5 * gRho_ * pot;
    out.gradient = gRho_ * grad;
    if (onEdge) {
      out.gradient.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    out.laplacian = -gRho_ * omegaSum;
  }
}

GravitySample PolyhedronGravity::evaluate(const Vector3d& x) const {
  GravitySample s;
  sums<true>(x, s);
  return s;
}

Vector3d PolyhedronGravity::acceleration(const Vector3d& x) const {
  GravitySample s;
  sums<false>(x, s);
  return s.acceleration;
}

void PolyhedronGravity::node(long long ix, long long iy, long long iz, double a[3],
                             double g[9]) const {
  const long long bx = floorDiv(ix, kBlock), by = floorDiv(iy, kBlock), bz = floorDiv(iz, kBlock);
  const std::uint64_t key = blockKey(bx, by, bz);
  Block* block = nullptr;
  {
    std::shared_lock lock(mutex_);
    const auto it = blocks_.find(key);
    if (it != blocks_.end()) {
      block = it->second.get();
    }
  }
  if (block == nullptr) {
    std::unique_lock lock(mutex_);
    auto& slot = blocks_[key];
    if (!slot) {
      slot = std::make_unique<Block>();
    }
    block = slot.get();
  }
  const auto lx = static_cast<int>(ix - bx * kBlock), ly = static_cast<int>(iy - by * kBlock),
             lz = static_cast<int>(iz - bz * kBlock);
  Node& n = block->nodes[(lz * kBlock + ly) * kBlock + lx];
  if (n.state.load(std::memory_order_acquire) == 2) {
    std::copy(n.a, n.a + 3, a);
    std::copy(n.g, n.g + 9, g);
    return;
  }
  const Vector3d at =
      Vector3d(static_cast<double>(ix), static_cast<double>(iy), static_cast<double>(iz)) *
      spacing_;
  GravitySample s = evaluate(at);
  // A node on an edge or vertex of the mesh (a mesh with vertices on round coordinates
  // puts them on the lattice) has no gradient (it is unbounded there): such a node holds
  // the secant slopes of a across its neighbours half a cell away, which the Hermite
  // cells on either side interpolate without overshoot.
  if (!s.gradient.allFinite()) {
    const double d = 0.5 * spacing_;
    for (int j = 0; j < 3; ++j) {
      s.gradient.col(j) =
          (acceleration(at + d * Vector3d::Unit(j)) - acceleration(at - d * Vector3d::Unit(j))) /
          (2.0 * d);
    }
    s.gradient = 0.5 * (s.gradient + s.gradient.transpose()).eval();
  }
  for (int i = 0; i < 3; ++i) {
    a[i] = s.acceleration[i];
    for (int j = 0; j < 3; ++j) {
      g[3 * i + j] = s.gradient(i, j);
    }
  }
  std::uint8_t expected = 0;
  if (n.state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
    std::copy(a, a + 3, n.a);
    std::copy(g, g + 9, n.g);
    n.state.store(2, std::memory_order_release);
  }
  // Another thread is storing the same values: ours are identical, use them.
}

void PolyhedronGravity::cell(const Vector3d& x, long long i0[3], double basis[3][2][2][3]) const {
  const Vector3d u = x / spacing_;
  for (int d = 0; d < 3; ++d) {
    const double f = std::floor(u[d]);
    i0[d] = static_cast<long long>(f);
    hermite(u[d] - f, spacing_, basis[d]);
  }
}

SmoothGravity PolyhedronGravity::smooth(const Vector3d& x) const {
  long long i0[3];
  double basis[3][2][2][3];
  cell(x, i0, basis);
  double acc[3][10] = {};
  double a[3], g[9];
  for (int corner = 0; corner < 8; ++corner) {
    const int c[3] = {corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
    node(i0[0] + c[0], i0[1] + c[1], i0[2] + c[2], a, g);
    for (int o = 0; o < 10; ++o) {
      const int ox = kOrders[o][0], oy = kOrders[o][1], oz = kOrders[o][2];
      const double vx = basis[0][c[0]][0][ox], vy = basis[1][c[1]][0][oy],
                   vz = basis[2][c[2]][0][oz];
      const double wx = basis[0][c[0]][1][ox], wy = basis[1][c[1]][1][oy],
                   wz = basis[2][c[2]][1][oz];
      const double bValue = vx * vy * vz;
      const double bx = wx * vy * vz, by = vx * wy * vz, bz = vx * vy * wz;
      for (int i = 0; i < 3; ++i) {
        acc[i][o] += a[i] * bValue + g[3 * i] * bx + g[3 * i + 1] * by + g[3 * i + 2] * bz;
      }
    }
  }
  SmoothGravity s;
  for (int i = 0; i < 3; ++i) {
    s.acceleration[i] = acc[i][0];
    s.jacobian(i, 0) = acc[i][1];
    s.jacobian(i, 1) = acc[i][2];
    s.jacobian(i, 2) = acc[i][3];
    Matrix3d& H = s.hessian[static_cast<std::size_t>(i)];
    H(0, 0) = acc[i][4];
    H(1, 1) = acc[i][5];
    H(2, 2) = acc[i][6];
    H(0, 1) = H(1, 0) = acc[i][7];
    H(0, 2) = H(2, 0) = acc[i][8];
    H(1, 2) = H(2, 1) = acc[i][9];
  }
  return s;
}

Vector3d PolyhedronGravity::smoothAcceleration(const Vector3d& x) const {
  long long i0[3];
  double basis[3][2][2][3];
  cell(x, i0, basis);
  Vector3d out = Vector3d::Zero();
  double a[3], g[9];
  for (int corner = 0; corner < 8; ++corner) {
    const int c[3] = {corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
    node(i0[0] + c[0], i0[1] + c[1], i0[2] + c[2], a, g);
    const double vx = basis[0][c[0]][0][0], vy = basis[1][c[1]][0][0], vz = basis[2][c[2]][0][0];
    const double wx = basis[0][c[0]][1][0], wy = basis[1][c[1]][1][0], wz = basis[2][c[2]][1][0];
    const double bValue = vx * vy * vz;
    const double bx = wx * vy * vz, by = vx * wy * vz, bz = vx * vy * wz;
    for (int i = 0; i < 3; ++i) {
      out[i] += a[i] * bValue + g[3 * i] * bx + g[3 * i + 1] * by + g[3 * i + 2] * bz;
    }
  }
  return out;
}

std::size_t PolyhedronGravity::cachedNodes() const {
  std::shared_lock lock(mutex_);
  std::size_t n = 0;
  for (const auto& [key, block] : blocks_) {
    for (const Node& node : block->nodes) {
      n += node.state.load(std::memory_order_acquire) == 2 ? 1 : 0;
    }
  }
  return n;
}

}  // namespace cubeplan::planner
