#pragma once

#include <cstdint>

#include "scene/mesh.hpp"

/// A procedural patch of asteroid surface with an impact crater, for the crater-sampling
/// scenarios. The shipped resources/meshes/crater.stl is makeCraterMesh() with the default
/// parameters written by writeBinaryStl(); tests/scene/test_crater.cpp checks that it
/// matches the generator and rewrites it when the environment variable
/// CUBEPLAN_REGENERATE_RESOURCES is set to 1.
namespace cubeplan::scene {

/// Frame: z up (away from the surface), the crater centred on the origin; the surrounding
/// plain lies near z = 0.
struct CraterParameters {
  double size = 12.0;       ///< side of the square patch, m (x, y ∈ [−size/2, size/2])
  int cells = 48;           ///< grid cells per side: 2·cells² triangles, (cells + 1)² vertices
  double radius = 3.0;      ///< rim radius R, m (< size/2)
  double depth = 1.0;       ///< floor depth below the plain, m (≥ 0)
  double rimHeight = 0.3;   ///< rim crest above the plain, m (≥ 0)
  double roughness = 0.02;  ///< amplitude of the value-noise roughness, m (≥ 0)
  double roughnessWavelength = 0.75;  ///< lattice spacing of the coarse noise octave, m (> 0)
  int boulders = 6;                   ///< number of boulders (0…1000)
  double boulderRadiusMin = 0.25;     ///< m, > 0
  double boulderRadiusMax = 0.45;     ///< m, ≥ boulderRadiusMin
  double boulderKeepOut = 1.2;        ///< no boulder centre closer than this to the crater axis, m
  std::uint64_t seed = 7;             ///< roughness and boulder placement
};

/// Height of the surface at (x, y), m:
///   bowl  (D + H)(r/R)² − D for r ≤ R, and the ejecta blanket H (R/r)³ beyond the rim,
///   plus two octaves of seeded value noise (amplitude `roughness`, smoothstep-interpolated
///   lattice values) and hemispheroidal boulders (height 0.6 × their radius).
/// Only +, −, ×, ÷ and sqrt are used, so the result is bit-reproducible on any IEEE-754
/// platform (no libm transcendental functions, no std distributions).
/// Throws planner::InvalidInput naming "crater.<field>" for invalid parameters.
double craterHeight(const CraterParameters& parameters, double x, double y);

/// The height field sampled on a square grid: (cells + 1)² shared (welded) vertices and
/// 2·cells² triangles, every one counter-clockwise seen from above (normal z > 0). An open
/// surface (its border edges are boundary edges), so importMesh() warns that it is not
/// watertight. Throws planner::InvalidInput naming "crater.<field>".
TriangleMesh makeCraterMesh(const CraterParameters& parameters = {});

/// A closed block of asteroid around the crater patch, for the polyhedron-gravity
/// variants (resources/meshes/crater-body.stl, checked like crater.stl by
/// tests/scene/test_crater.cpp).
struct CraterBodyParameters {
  CraterParameters crater;   ///< the patch: its grid vertices are makeCraterMesh()'s
  double halfWidth = 100.0;  ///< the top spans x, y ∈ [−halfWidth, halfWidth], m
  double depth = 120.0;      ///< the flat bottom at z = −depth, m
  double growth = 1.5;       ///< cell-size ratio of the graded grid outside the patch (> 1)
  double curvature = 150.0;  ///< radius of the fall-off outside the patch, m (> 0)
};

/// The top is the crater height field (craterHeight) on a grid that is the patch's own
/// grid inside |x|, |y| ≤ size/2 and grows geometrically by `growth` beyond it up to
/// ±halfWidth, lowered outside the patch by d²/(2·curvature) (d the distance beyond the
/// patch's square, so the patch itself is unchanged and the surface stays C¹); vertical
/// side walls; a flat bottom fanned from its centre. Closed and consistently oriented
/// (outward normals). Throws planner::InvalidInput naming "crater_body.<field>" or
/// "crater.<field>".
TriangleMesh makeCraterBodyMesh(const CraterBodyParameters& parameters = {});

}  // namespace cubeplan::scene
