#pragma once
// The erosion of the blade at the end of a window: its tally becomes wear (W_E = alpha S_E,
// wear/wear_law.hpp), the mesh moves inward (wear/erosion.hpp), and the worn mesh must pass
// the validation (wear/validate.hpp) and the mass balance before the state changes.
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/sim/case.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/erosion.hpp"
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
};

// A worn mesh that failed validation or the mass balance: never written as a checkpoint, but
// carried out so the caller can save it for diagnosis.
class MeshRejected : public Error {
 public:
  MeshRejected(const std::string& message, MatrixX3d V, MatrixX3i F) : Error(message), V_m(std::move(V)), F(std::move(F)) {}
  MatrixX3d V_m;
  MatrixX3i F;
};

// Erodes the blade of a state whose window just completed. A pooled tally (Tally::members >= 2)
// counts as members x the window's duration. Throws WornThroughError (nothing changed in the
// blade), MeshRejected, or Error.
WearReport erode_blade(const Case& c, State& s);

}  // namespace wearstep
