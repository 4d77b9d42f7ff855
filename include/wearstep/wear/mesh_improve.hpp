#pragma once
// Mesh improvement of a worn blade, as a pure function over V/F meshes: edge flips and vertex
// relocation within the surface where triangles have become poorly shaped, keeping the
// original blade's sharp features, the worn surface and each vertex's wear depth. Run after an
// erosion (wear/blade_wear.hpp); see docs/physics.md section 7.
#include <array>
#include <cstdint>
#include <vector>

#include "wearstep/core/types.hpp"
#include "wearstep/wear/mesh_features.hpp"

namespace wearstep {

struct MeshImproveOptions {
  // Triangles whose quality (min_triangle_quality's 4 sqrt(3) A / sum l^2) is below this are
  // improved: their edges are flip candidates and their vertices relocation candidates.
  double quality_threshold = 0.5;
  // An edge is flipped only where the worn quad is this flat: the two triangles before the flip,
  // and the two after, differ in normal by at most this angle, so the flip hardly changes the
  // surface or the volume.
  double max_flip_dihedral_deg = 5.0;
  // A relocated face vertex's worn ring must be this flat (every ring triangle's normal within
  // this angle of the vertex normal: the ring is a graph over its tangent plane), a ridge
  // vertex's two worn ridge segments this straight. The vertex stays on the worn surface however
  // curved it is (it is projected onto it); the limit only keeps the projection well defined.
  double max_relocation_bend_deg = 30.0;
  // No changed worn triangle may have less than this fraction of its original triangle's area
  // (erosion refuses a triangle under 1% of its original, wear/erosion.hpp).
  double min_area_fraction = 0.05;
  // Which of the two operations run (both by default; one alone for tests and measurements).
  bool flip = true;
  bool relocate = true;
  // Rounds of (flips, then one relocation sweep); they stop early once a round changes nothing.
  int max_rounds = 8;
};

struct MeshImproveReport {
  int rounds = 0;
  int flips = 0;
  int vertices_moved = 0;           // distinct vertices relocated at least once
  double min_quality_before = 0.0;
  double min_quality_after = 0.0;
  double volume_change_m3 = 0.0;    // volume after - before
  // Largest |change| of a vertex's distance to the original surface (vertex_wear_depth), over
  // the vertices moved: how much the depth varies along the worn surface over the moves.
  double max_depth_change_m = 0.0;
  // Triangles whose vertices a flip exchanged, grouped: the triangles of each group together
  // cover the same piece of surface before and after (a triangle flipped twice joins the groups
  // of both of its flips). Sorted groups, each sorted ascending. Empty when no flip was made.
  std::vector<std::vector<std::int32_t>> flip_groups;
};

struct ImprovedMesh {
  MatrixX3d V_m;            // worn vertices
  MatrixX3i F;              // triangles (same count, same orientation convention)
  MatrixX3d V_original_m;   // the original (unworn) position of each vertex, on the original surface
  MeshImproveReport report;
};

// Improves the worn mesh (V, F) whose vertices' unworn positions are V_original (the original
// surface is (V_original, F)) where triangles have quality below options.quality_threshold.
// features: detect_features of (V_original, F).
//
// - Flips: an edge that is not a feature edge, of a triangle below the threshold, is flipped
//   when the flip raises the smaller quality of its two triangles, the new edge is not an edge
//   already, the worn quad is flat (max_flip_dihedral_deg) and no triangle turns over on the
//   worn or the original mesh.
// - Relocation (Gauss-Seidel, in vertex order): a vertex of a triangle below the threshold
//   moves to the best of a few trial points (toward its ring's area-weighted centroid and its
//   link's mean, and a compass of eight tangent directions at three step lengths), taken to the
//   worn surface of the INPUT mesh: a face vertex to the nearest point of the input triangles of
//   its own original face around its ring, a ridge vertex to a point of the input ridge polyline
//   through it and its two ridge neighbours, a corner never. Its original position is the same
//   barycentric combination of that input triangle's original positions (face vertex) or the
//   same fraction of the original ridge segment (ridge vertex). Trial points are ranked by the
//   smallest quality of the ring; the best is kept if it raises that quality and turns no ring
//   triangle over (worn or original) nor shrinks one below min_area_fraction of its original.
//   So every vertex stays on the eroded surface (to rounding), however curved; its wear depth is
//   re-derived at the new point as its distance to the original surface (on a face, the
//   barycentric interpolation of the input triangle's depths to that face's plane).
// Only vertices whose original ring is planar (face) or whose original ridge is straight
// (ridge) move, so the original surface is unchanged as a set. Throws Error on bad input
// (sizes, indices, options, features of another mesh).
ImprovedMesh improve_mesh(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V_original,
                          const MeshFeatures& features, const MeshImproveOptions& options = {});

}  // namespace wearstep
