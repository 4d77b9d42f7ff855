#pragma once
// The erosion of the blade at the end of a window: its tally becomes wear (W_E = alpha S_E,
// wear/wear_law.hpp), the mesh moves inward (wear/erosion.hpp), and the worn mesh must pass
// the validation (wear/validate.hpp) and the mass balance before the state changes.
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/sim/case.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/erosion.hpp"
#include "wearstep/wear/mesh_improve.hpp"
#include "wearstep/wear/validate.hpp"
#include "wearstep/wear/wear_measures.hpp"

namespace wearstep {

struct WearReport {
  double alpha_m_per_W = 0.0;        // the per-triangle law's coefficient (0 under wear.law = per_area)
  double alpha = 0.0;                // the coefficient used: m/W (per_triangle) or m^3/W (per_area)
  bool per_area = false;             // wear.law = per_area
  bool calibrated_now = false;       // alpha was calibrated on this window
  int calibration_triangle = -1;     // where (calibrated_now only)
  int calibration_disc_triangles = 0;        // triangles of its smoothing disc (1 unsmoothed)
  double calibration_relative_error = 0.0;   // of its (disc's) shear energy, from the window's blocks
  double max_node_motion_m = 0.0;    // largest vertex displacement of this erosion
  double window_s = 0.0;              // the window's duration (an ensemble's: its members' summed)
  double max_wear_m = 0.0;           // largest W_E of this window
  int max_wear_triangle = -1;
  ErosionReport erosion;
  MassBalance balance;
  MeshCheck check;
  double max_vertex_depth_m = 0.0;   // cumulative, after this erosion
  Vec3 max_vertex_depth_at_m = Vec3::Zero();
  // The mesh improvement after the erosion (wear.min_triangle_quality): whether it ran, whether
  // its mesh passed the checks and replaced the eroded one (else why not), what it did, and its
  // wall time (validation included).
  bool improve_ran = false;
  bool improve_accepted = false;
  std::string improve_refusal;
  MeshImproveReport improve;
  double improve_wall_s = 0.0;
  // The local remesh before the erosion (edge collapse around triangles the erosion could not
  // move, wear/mesh_collapse.hpp): whether it ran, the erosion attempts it took, what it removed.
  struct Remesh {
    bool ran = false;
    int attempts = 0;
    int collapses = 0;
    int vertices_removed = 0;
    int triangles_removed = 0;
    double volume_change_m3 = 0.0;   // of the collapses (not counted in the mass balance)
    double min_quality_after = 0.0;  // of the remeshed mesh before the erosion
  } remesh;
};

// A worn mesh that failed validation or the mass balance: never written as a checkpoint, but
// carried out so the caller can save it for diagnosis.
class MeshRejected : public Error {
 public:
  MeshRejected(const std::string& message, MatrixX3d V, MatrixX3i F) : Error(message), V_m(std::move(V)), F(std::move(F)) {}
  MatrixX3d V_m;
  MatrixX3i F;
};

// After an improvement changed F (before: the eroded mesh, improved: what replaces it), carries
// what the state keys by triangle over to the new triangles; only the triangles of
// improved.report.flip_groups change. Each group covers the same surface before and after, so
// - wall contacts (WallHistory) on a group's triangle go to the group's new triangle nearest to
//   the particle's centre (blade frame), and the wall history is sorted again by (particle id,
//   wall, triangle);
// - the tally's sums (energies, impulse, distance, time, counts) of a group are pooled and shared
//   among its new triangles in proportion to their areas (counts by largest remainder, so they
//   still add up), its sums of squares by the squares of those shares;
// - last_depth_m takes the group's area-weighted mean depth on every new triangle.
void carry_triangle_data(State& s, const MatrixX3d& V_before, const MatrixX3i& F_before, const ImprovedMesh& improved);

// After edge collapses renumbered the triangles (triangle_map: old -> new, removed: the old
// triangle is gone, its data carried by the one it maps to; n_triangles: the new count), carries
// the state's per-triangle data over: the tally's sums (and sums of squares, the triangles'
// blocks taken as independent) and counts add up on the new triangle, so every total is kept;
// last_depth_m is a survivor's own (0 where only removed triangles map, which cannot happen);
// wall contacts on the blade go to the mapped triangle, a removed triangle's dropped where the
// particle already has a contact on that triangle; the wall history is sorted again by
// (particle id, wall, triangle). Vertices and the mesh itself are the caller's.
void carry_collapse(State& s, const std::vector<std::int32_t>& triangle_map,
                    const std::vector<std::uint8_t>& removed, std::size_t n_triangles);

// Erodes the blade of a state whose window just completed. A pooled tally (Tally::members >= 2)
// counts as members x the window's duration. With wear.min_triangle_quality > 0 (full bowl) and
// a worn triangle below it, the eroded and validated mesh is then improved (improve_mesh) and
// replaces the eroded one if it passes validate_mesh and keeps the feature edges; the mass
// balance is that of the erosion. Throws WornThroughError (nothing changed in the
// blade), MeshRejected, or Error.
WearReport erode_blade(const Case& c, State& s);

}  // namespace wearstep
