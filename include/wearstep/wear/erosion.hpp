#pragma once
// Node motion of erosion, as a pure function over V/F meshes: face offsetting (paper eq 7; Jiao
// 2007, J. Comput. Phys. 220) in inversion-free sub-steps with tangential smoothing, refused where
// the blade would wear through. It moves vertices by the kinds of wear/mesh_features.hpp; what
// the wear did is measured by wear/wear_measures.hpp. See docs/physics.md section 7.
#include <cstdint>
#include <string>
#include <vector>

#include "wearstep/core/error.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/wear/mesh_features.hpp"

namespace wearstep {

struct ErosionOptions {
  // A sub-step moves no vertex by more than this fraction of the smallest altitude of its
  // triangles; a sub-step that still flips a triangle (turns it by 90 degrees or more from the
  // previous sub-step or from the original blade) or collapses one is halved.
  double max_step_fraction = 0.3;
  // A triangle has collapsed when its area falls below this fraction of its original area.
  double min_area_fraction = 0.01;
  int max_substeps = 1000;
  // Tangential smoothing after each sub-step: Jacobi iterations that move a vertex by
  // smoothing_weight times the way to its neighbours' mean, projected on its tangent plane
  // (face), its ridge line (ridge) or not at all (corner).
  double smoothing_weight = 0.5;
  int smoothing_iterations = 10;
  // Smoothing moves that are smaller than this fraction of the local altitude are skipped, so a
  // patch that is already regular stays exactly where wear put it and wear stays local.
  double smoothing_dead_zone_fraction = 1e-3;
  // Eigen-directions weaker than this fraction of the strongest are dropped even where the
  // vertex kind would keep them (nearly parallel planes have an ill-conditioned intersection).
  double eigenvalue_floor = 1e-3;
  // The blade counts as worn through where less than this thickness would remain.
  double worn_through_margin_m = 1e-5;
};

struct ErosionReport {
  int substeps = 0;
  double volume_before_m3 = 0.0;
  double volume_after_m3 = 0.0;
  double expected_volume_m3 = 0.0;   // sum_E W_E A_E with the areas before erosion
  double min_quality = 0.0;          // min_triangle_quality of the worn mesh
  double max_depth_m = 0.0;          // largest W_E
  Vec3 max_depth_at_m = Vec3::Zero();  // centroid of that triangle on the worn mesh
  // Smallest material thickness estimated to remain along a moving vertex's inward direction,
  // and the vertex position (before erosion); infinite if no vertex moves or no ray hits.
  double min_thickness_left_m = 0.0;
  Vec3 min_thickness_at_m = Vec3::Zero();
};

// Thrown by erode when the requested wear would leave less than the margin of material
// somewhere; V is left unchanged. position_m is the vertex in the blade frame.
class WornThroughError : public Error {
 public:
  WornThroughError(const std::string& message, std::int32_t vertex, const Vec3& position_m, double thickness_m,
                   double depth_m)
      : Error(message), vertex(vertex), position_m(position_m), thickness_m(thickness_m), depth_m(depth_m) {}
  std::int32_t vertex;
  Vec3 position_m;     // where it wears through
  double thickness_m;  // material along the inward direction before this erosion
  double depth_m;      // what this erosion would remove there, from both sides
};

// Thrown by erode when a sub-step flips or collapses a triangle however small it is made (the
// mesh needs a local remesh there, wear/mesh_collapse.hpp); V is left unchanged.
class ErosionStuckError : public Error {
 public:
  ErosionStuckError(const std::string& message, std::int32_t triangle, const Vec3& position_m, bool flipped)
      : Error(message), triangle(triangle), position_m(position_m), flipped(flipped) {}
  std::int32_t triangle;
  Vec3 position_m;  // its centroid at the sub-step that could not be made (blade frame)
  bool flipped;     // it would flip (else: shrink below the allowed fraction of its area)
};

// The displacement of every vertex for the whole of wear_depth_m on the planes of (V, F): the
// first sub-step's linearisation (see erode), what the erosion is about to do to each vertex.
MatrixX3d erosion_displacement_m(const MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                                 const std::vector<double>& wear_depth_m, const ErosionOptions& options = {});

// Moves V (#V x 3) so that every triangle E of F (#F x 3) recedes inward by wear_depth_m[E]
// (#F, >= 0, metres). Each sub-step offsets every triangle plane by its share of the depth and
// moves vertex i to the weighted least-squares intersection of the offset planes of its
// triangles, u_i = sum_{j kept} (e_j . b / l_j) e_j with A = sum_E A_E n_E n_E^T = sum l_j e_j e_j^T
// and b = -sum_E A_E d_E n_E, keeping the kind(i) strongest directions. For a face vertex on a
// flat patch this is paper eq 7 with beta_iE = A_E / sum_{E' incident to i} A_E' (area weights):
// the vertex moves along the normal by the area-weighted mean depth, which makes the volume
// removed equal sum_E W_E A_E to first order exactly. A ridge vertex moves to where the offset
// planes of its two sectors meet (no motion along the ridge), a corner to where all meet.
// Throws WornThroughError (see above), ErosionStuckError (no admissible sub-step) or Error (bad sizes, negative or non-finite depths, no
// admissible sub-step, too many sub-steps); on any throw V is unchanged.
ErosionReport erode(MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                    const std::vector<double>& wear_depth_m, const ErosionOptions& options = {});

}  // namespace wearstep
