#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <vector>

/// The gravity of a homogeneous (constant-density) polyhedron, after Werner and Scheeres,
/// "Exterior gravitation of a polyhedron derived and compared with harmonic and mascon
/// gravitation representations of asteroid 4769 Castalia" (Celest. Mech. 65, 1997).
///
/// With Gρ the gravitational constant times the density, r_e the vector from the field
/// point to a point of edge e, r_f to a point of face f, n_f the outward unit normal and
/// ν_f^e the outward normal of edge e in the plane of face f:
///   F_f = n_f n_fᵀ,  E_e = n_A ν_A^eᵀ + n_B ν_B^eᵀ (A, B the faces of the edge),
///   L_e = ln((r_i + r_j + e)/(r_i + r_j − e))  (r_i, r_j distances to the edge's ends,
///         e its length),
///   ω_f = the signed solid angle of face f seen from the field point
///         (2 atan2(r₁·(r₂×r₃), r₁r₂r₃ + r₁(r₂·r₃) + r₂(r₃·r₁) + r₃(r₁·r₂))),
///   U   = ½Gρ Σ_e r_eᵀE_e r_e L_e − ½Gρ Σ_f r_fᵀF_f r_f ω_f   (U > 0, a = ∇U),
///   a   = −Gρ Σ_e E_e r_e L_e + Gρ Σ_f F_f r_f ω_f,
///   ∇a  = Gρ Σ_e E_e L_e − Gρ Σ_f F_f ω_f,
///   ∇²U = −Gρ Σ_f ω_f: −4πGρ inside the body, 0 outside (tr E_e = 0, tr F_f = 1).
/// The field is exact for the polyhedron (no series, no truncation) inside and outside;
/// the acceleration is continuous everywhere, its gradient jumps by 4πGρ n nᵀ across a
/// face and has a logarithmic singularity on an edge.
///
/// Planning evaluates the field at every control point of every sample, so it uses the
/// cached field (`smooth`): a lattice of spacing h whose nodes hold the exact a and ∇a,
/// filled on first use (thread-safe; the values do not depend on which thread computed
/// them), and interpolated in each cell by tensor-product cubic Hermite polynomials
/// through the nodes' a and ∇a (the nodes' cross derivatives taken as zero). The
/// interpolant is C¹ (its Jacobian is continuous, so the flatness map's attitude rate is)
/// and its first and second derivatives are those of the interpolant itself, so the
/// flatness and inversion maps and the integrator see one consistent field.
namespace cubeplan::planner {

/// The exact field at one point.
struct GravitySample {
  double potential = 0.0;                                  ///< U, m²/s² (positive)
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< a = ∇U, m/s²
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();      ///< ∇a, 1/s² (symmetric)
  double laplacian = 0.0;                                  ///< −Gρ Σ ω_f, 1/s²
};

/// The cached (interpolated) field at one point, with its derivatives.
struct SmoothGravity {
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< ã(x)
  Eigen::Matrix3d jacobian = Eigen::Matrix3d::Zero();      ///< ∂ã_i/∂x_j
  std::array<Eigen::Matrix3d, 3> hessian{};  ///< hessian[i](j,k) = ∂²ã_i/∂x_j∂x_k
};

class PolyhedronGravity {
 public:
  /// `vertices`/`triangles` in the frame, m. The mesh must be closed and consistently
  /// oriented: every directed edge (i → j) of a triangle appears exactly once and its
  /// reverse (j → i) in exactly one other triangle. Triangles wound inward (negative
  /// volume) are reversed. `gm` > 0: G M in m³/s² (the density follows from the volume);
  /// or `density` > 0 in kg/m³ with gm = 0. `cacheSpacing` > 0: the lattice spacing h of
  /// smooth(), m. Throws InvalidInput naming `field` (e.g. "environment.body") for an
  /// open, non-manifold or inconsistently oriented mesh, a degenerate triangle, zero
  /// volume, or non-finite coordinates; "environment.density" / "environment.gm" /
  /// "cache_spacing" for those values.
  PolyhedronGravity(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> triangles,
                    double density, double gm, double cacheSpacing = 0.25,
                    const std::string& field = "environment.body");
  ~PolyhedronGravity();
  PolyhedronGravity(const PolyhedronGravity&) = delete;
  PolyhedronGravity& operator=(const PolyhedronGravity&) = delete;

  /// The lattice spacing the scene uses, m (error measured in docs/engine.md).
  static constexpr double kDefaultCacheSpacing = 0.5;
  /// G = 6.67430e-11 m³/(kg s²) (CODATA 2018).
  static constexpr double kGravitationalConstant = 6.67430e-11;

  /// The exact Werner–Scheeres field at x (frame axes). On an edge or vertex of the mesh
  /// (within rounding) a and U are their limits there and the gradient, which is
  /// unbounded, is NaN; smooth() gives such a lattice node the secant slopes of a over
  /// ±h/2.
  GravitySample evaluate(const Eigen::Vector3d& x) const;
  /// The acceleration alone (the same sums without the potential and gradient).
  Eigen::Vector3d acceleration(const Eigen::Vector3d& x) const;
  /// The cached field: see the namespace comment. Safe to call concurrently.
  SmoothGravity smooth(const Eigen::Vector3d& x) const;
  /// ã(x) alone.
  Eigen::Vector3d smoothAcceleration(const Eigen::Vector3d& x) const;

  double volume() const { return volume_; }
  const Eigen::Vector3d& centerOfMass() const { return centroid_; }
  double gm() const { return gRho_ * volume_; }
  double density() const { return gRho_ / kGravitationalConstant; }
  double cacheSpacing() const { return spacing_; }
  std::size_t faceCount() const { return faces_.size(); }
  std::size_t edgeCount() const { return edges_.size(); }
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  /// Lattice nodes computed so far (for tests and benchmarks).
  std::size_t cachedNodes() const;

 private:
  struct Face {
    int a, b, c;
    Eigen::Vector3d n;
  };
  struct Edge {
    int i, j;
    double length;
    Eigen::Matrix3d E;
  };
  struct Node {
    std::atomic<std::uint8_t> state{0};  // 0 empty, 1 being computed, 2 ready
    double a[3];
    double g[9];
  };
  static constexpr int kBlock = 8;  // nodes per block side
  struct Block {
    Node nodes[kBlock * kBlock * kBlock];
  };

  template <bool kFull>
  void sums(const Eigen::Vector3d& x, GravitySample& out) const;
  void node(long long ix, long long iy, long long iz, double a[3], double g[9]) const;
  /// The lattice cell holding x (its lowest corner i0) and the Hermite basis along each
  /// axis at x, as smooth() and smoothAcceleration() both use them.
  void cell(const Eigen::Vector3d& x, long long i0[3], double basis[3][2][2][3]) const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Face> faces_;
  std::vector<Edge> edges_;
  double gRho_ = 0.0;
  double volume_ = 0.0;
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  double spacing_ = 0.25;
  mutable std::shared_mutex mutex_;
  mutable std::unordered_map<std::uint64_t, std::unique_ptr<Block>> blocks_;
};

}  // namespace cubeplan::planner
