#pragma once
// Local remesh of a worn blade by edge collapse, as a pure function over V/F meshes: where wear
// has crowded vertices together (a worn face or ridge compressed, a ridge about to run over the
// next column of vertices), short edges are collapsed so that fewer vertices share the space,
// keeping the original blade's feature edges, the worn surface and every surviving vertex's
// original position. Run before an erosion where the erosion needs it (wear/blade_wear.cpp);
// see docs/physics.md section 7.
#include <array>
#include <cstdint>
#include <vector>

#include "wearstep/core/types.hpp"
#include "wearstep/wear/mesh_features.hpp"

namespace wearstep {

struct EdgeCollapseOptions {
  // Each changed worn triangle keeps at least this fraction of its original triangle's area
  // (the original mesh after the collapse), so erosion (1%) does not refuse it at once.
  double min_area_fraction = 0.05;
  // The collapse leaves no ring triangle of quality below the smaller of this and the ring's
  // smallest quality before.
  double min_quality = 0.2;
  // A changed worn triangle turns by at most this angle (the collapse hardly changes the surface).
  double max_turn_deg = 30.0;
  // |volume change| of one collapse, as a fraction of (area of the changed triangles) x (length
  // of the collapsed edge): on a flat patch it is 0, on a worn curved one small.
  double max_volume_fraction = 0.05;
};

struct EdgeCollapseReport {
  int collapses = 0;                 // = vertices removed
  int triangles_removed = 0;         // 2 per collapse
  int refused = 0;                   // candidate edges tried and refused (or gone by then)
  double min_quality_before = 0.0;   // of the whole mesh
  double min_quality_after = 0.0;
  double volume_change_m3 = 0.0;     // after - before
};

struct CollapsedMesh {
  MatrixX3d V_m;           // worn vertices (fewer), renumbered keeping the order of the survivors
  MatrixX3i F;             // triangles (fewer), renumbered keeping the order of the survivors
  MatrixX3d V_original_m;  // original position of each surviving vertex
  // Old vertex -> new vertex, or -1 for a removed vertex.
  std::vector<std::int32_t> vertex_map;
  // Old triangle -> the new triangle that carries its data: itself (renumbered) for a survivor;
  // for a removed triangle, the surviving triangle across its edge from the removed vertex (the
  // one that grew over its place), followed through later collapses.
  std::vector<std::int32_t> triangle_map;
  std::vector<std::uint8_t> triangle_removed;  // old triangle was removed (1) or survives (0)
  EdgeCollapseReport report;
};

// Tries to collapse each candidate edge (vertex pairs of the input numbering, taken in the given
// order; edges gone by then are skipped) of the worn mesh (V, F) whose original is (V_original, F).
// features: detect_features of (V_original, F).
//
// A collapse removes one end vertex r and its two triangles on the edge and gives its other
// triangles to the kept end k, which stays where it is or (both face vertices of one face, or
// both ridge vertices of one ridge) moves to the edge's midpoint, worn and original alike. So
// every surviving vertex lies on the input worn surface (an input vertex or the midpoint of an
// input edge) and its original position on the original surface; its wear depth (its distance to
// the original surface) is re-derived from there. Allowed removals: a face vertex onto any
// neighbour; a ridge vertex only onto a ridge neighbour (along its feature edge) and only where
// its original ridge is straight; a corner never. The best allowed placement (largest smallest
// ring quality) is taken, and only if it
// - keeps the mesh a closed 2-manifold (the two ends share exactly the two opposite vertices,
//   each of which keeps at least three neighbours);
// - turns no changed triangle over on the worn mesh (against itself before, and against its
//   original triangle) or on the original mesh (every original triangle stays in its plane,
//   the same way up), shrinks none below min_area_fraction, turns none by more than max_turn_deg;
// - keeps the feature edges (the feature graph with the edge contracted) and every kind;
// - keeps the ring's quality (min_quality) and the volume (max_volume_fraction).
// Throws Error on bad input (sizes, indices, features of another mesh).
CollapsedMesh collapse_edges(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V_original,
                             const MeshFeatures& features,
                             const std::vector<std::array<std::int32_t, 2>>& candidates,
                             const EdgeCollapseOptions& options = {});

// A per-triangle sum (energy, count, ...) renumbered by a collapse: new[triangle_map[t]] += old[t],
// so the total is kept. n_new: the new triangle count. Throws Error on a size mismatch.
std::vector<double> renumber_triangle_sums(const std::vector<double>& old, const std::vector<std::int32_t>& triangle_map,
                                           std::size_t n_new);
std::vector<std::int64_t> renumber_triangle_sums(const std::vector<std::int64_t>& old,
                                                 const std::vector<std::int32_t>& triangle_map, std::size_t n_new);

}  // namespace wearstep
