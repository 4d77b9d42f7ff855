// Units and descriptions of the checkpoint datasets (include/wearstep/io/checkpoint_descriptions.hpp).
// A dataset added to the schema needs a row here: the writer refuses to write a dataset without
// one, and the docs test lists what is missing.
#include "wearstep/io/checkpoint_descriptions.hpp"

#include <map>

#include "checkpoint_schema.hpp"

namespace wearstep {
namespace {

const std::map<std::string_view, DatasetDescription, std::less<>>& table() {
  static const std::map<std::string_view, DatasetDescription, std::less<>> t = {
      {"/particles/id", {"1", "stable particle identity used by the contact histories"}},
      {"/particles/radius_m", {"m", "sphere radius; super-quadric: bounding radius"}},
      {"/particles/mass_kg", {"kg", "particle mass"}},
      {"/particles/inertia_kg_m2", {"kg m^2", "principal moments of inertia, body frame"}},
      {"/particles/shape", {"m, m, m, 1", "super-quadric half-extents a, b, c and blockiness m"}},
      {"/particles/orientation", {"1", "unit quaternion (w, x, y, z), body frame to bowl frame"}},
      {"/particles/x_m", {"m", "particle centre position, bowl frame"}},
      {"/particles/v_m_s", {"m/s", "particle velocity, bowl frame"}},
      {"/particles/omega_rad_s", {"rad/s", "particle angular velocity, bowl frame"}},
      {"/particles/force_N", {"N", "total force of the last force evaluation"}},
      {"/particles/torque_N_m", {"N m", "total torque of the last force evaluation"}},

      {"/contacts/pair/id_a", {"1", "particle id of the first particle of the pair"}},
      {"/contacts/pair/id_b", {"1", "particle id of the second particle of the pair"}},
      {"/contacts/pair/xi_m", {"m", "tangential spring displacement, bowl frame"}},
      {"/contacts/pair/warm_start", {"1", "super-quadric pairs: last contact normal (unit), where the next search starts"}},
      {"/contacts/pair/warm_start_frame", {"1", "super-quadric pairs: body frame of warm_start and warm_step, 0 id_a, 1 id_b"}},
      {"/contacts/pair/gap_m", {"m", "super-quadric pairs: certified lower bound of the separation left"}},
      {"/contacts/pair/image", {"1", "half bowl: 1 when the contact is with the mirror image of id_b"}},
      {"/contacts/pair/warm_step", {"1", "super-quadric pairs: change of warm_start over the last step"}},

      {"/contacts/wall/particle_id", {"1", "particle id of the wall contact"}},
      {"/contacts/wall/wall", {"1", "wall kind: 0 floor, 1 cylinder, 2 blade"}},
      {"/contacts/wall/triangle", {"1", "blade triangle owning the contact; -1 for floor and cylinder"}},
      {"/contacts/wall/normal", {"1", "unit contact normal (bowl frame; blade frame for the blade)"}},
      {"/contacts/wall/xi_m", {"m", "tangential spring displacement, same frame as normal"}},

      {"/blade/V_m", {"m", "current (worn) blade vertex positions, blade frame"}},
      {"/blade/F", {"1", "blade triangles as vertex indices, counter-clockwise seen from outside"}},
      {"/blade/V_original_m", {"m", "vertex positions of the unworn blade, blade frame"}},
      {"/blade/angle_rad", {"rad", "current blade angle about +z (bowl = Rz(angle) blade frame)"}},

      {"/tally/shear_energy_J", {"J", "per triangle: sum of abs(F_t . v_t) dt over the window (paper eq 5)"}},
      {"/tally/slip_energy_J", {"J", "per triangle: energy dissipated at the Coulomb cap"}},
      {"/tally/normal_impulse_N_s", {"N s", "per triangle: sum of F_n dt"}},
      {"/tally/sliding_distance_m", {"m", "per triangle: sum of abs(v_t) dt"}},
      {"/tally/contact_time_s", {"s", "per triangle: sum of dt over contact steps"}},
      {"/tally/contact_steps", {"1", "per triangle: number of (contact, step) pairs"}},
      {"/tally/contacts_started", {"1", "per triangle: contacts that began on it"}},
      {"/tally/shear_block_J", {"J", "per triangle: shear energy of the block in progress"}},
      {"/tally/shear_block_sq_J2", {"J^2", "per triangle: sum of squared energies of the completed blocks"}},
      {"/tally/blocks_done", {"1", "completed blocks of the current window (a pooled tally: of all its members)"}},
      {"/tally/members", {"1", "member windows pooled into this tally by wearstep erode; 0 for one window"}},
      {"/tally/member_shear_m2_J2",
       {"J^2", "per triangle, pooled tallies: sum of squared deviations of the members' shear energies from their mean"}},

      {"/series/time_s", {"s", "sample time"}},
      {"/series/torque_N_m", {"N m", "torque of the particles on the blade about +z (resisting: < 0)"}},
      {"/series/power_W", {"W", "power the blade puts into the particles"}},

      {"/wear/alpha_m_per_W", {"m/W", "wear coefficient in use, W_E = alpha S_E; 0 until given or calibrated"}},
      {"/wear/alpha_calibrated", {"1", "1 when alpha was calibrated on the first window"}},
      {"/wear/alpha_m3_per_W",
       {"m^3/W", "wear.law = per_area: coefficient in use, W_E = alpha_A S_E / A_E; 0 until given or calibrated"}},
      {"/wear/calibration_triangle", {"1", "triangle at the calibration statistic (wear.calibration); 0 if none"}},
      {"/wear/calibration_relative_error",
       {"1", "relative standard error of the calibration triangle's shear energy (of its disc's when smoothed); "
             "0 if not calibrated"}},
      {"/wear/vertex_depth_m", {"m", "cumulative wear depth of each vertex (distance to the original surface)"}},
      {"/wear/last_depth_m", {"m", "per triangle: wear depth W_E of the last erosion"}},
      {"/wear/history/step", {"1", "step index after each erosion"}},
      {"/wear/history/volume_m3", {"m^3", "blade volume after the erosion"}},
      {"/wear/history/volume_lost_m3", {"m^3", "blade volume before minus after the erosion"}},
      {"/wear/history/expected_loss_m3", {"m^3", "sum of W_E A_E of the erosion"}},
      {"/wear/history/max_depth_m", {"m", "largest cumulative vertex depth after the erosion"}},
      {"/wear/history/max_depth_at_m", {"m", "where the largest vertex depth is, blade frame"}},
      {"/wear/history/blade_power_W", {"W", "mean blade power of the window"}},
      {"/wear/history/substeps", {"1", "sub-steps the node motion needed"}},
      {"/wear/history/max_node_motion_m", {"m", "largest vertex displacement of the erosion (0 before format 7)"}},

      {"/run/step_index", {"1", "completed wear windows (checkpoint step-NNN)"}},
      {"/run/time_s", {"s", "simulated time since the start of init"}},
      {"/run/dt_s", {"s", "time step used inside this window"}},
      {"/run/window_steps_total", {"1", "time steps in one window"}},
      {"/run/window_steps_done", {"1", "time steps done in the current window"}},
      {"/run/window_start_time_s", {"s", "simulated time at window start"}},
      {"/run/window_start_angle_rad", {"rad", "blade angle at window start"}},
      {"/run/blade_energy_J", {"J", "energy the blade put into the particles so far in this window"}},
      {"/run/torque_impulse_N_m_s", {"N m s", "integral of the blade torque over the window so far"}},
      {"/run/rng_state", {"1", "random generator state (splitmix64)"}},

      {"/contact_stats/evaluated", {"1", "super-quadric contact calls past the cheap rejection"}},
      {"/contact_stats/touching", {"1", "of those, contacts with positive overlap"}},
      {"/contact_stats/fast_iterations", {"1", "Newton iterations, summed"}},
      {"/contact_stats/fallbacks", {"1", "calls where the fallback (expanding polytope) ran"}},
      {"/contact_stats/failures", {"1", "calls where the fallback too missed its tolerance"}},
      {"/contact_stats/worst_residual", {"1", "largest overlap error relative to the smallest half-extent"}},

      {"/case/text", {"text", "the resolved case file"}},

      {"/provenance/code_version", {"text", "wearstep version that wrote the file"}},
      {"/provenance/threads", {"1", "threads used"}},
      {"/provenance/wall_time_s", {"s", "wall-clock time spent"}},
      {"/provenance/parent_hash", {"text", "content hash of the checkpoint this one continues (empty for init)"}},
      {"/provenance/host", {"text", "host name"}},
      {"/provenance/created_utc", {"text", "creation time, UTC"}},
      {"/provenance/command", {"text", "the command line that produced the file"}},
      {"/provenance/lineage", {"text", "ancestors back to step 0, oldest first: <content hash> <command>"}},
      {"/provenance/window_start_key", {"text", "window-start key of the checkpoint the window started from"}},
      {"/provenance/members", {"text", "members pooled by wearstep erode, first first: <content hash> <command>"}},
  };
  return t;
}

// Collects the dataset paths of the schema walk.
struct PathCollector {
  std::vector<std::string> paths;
  void group(const char*) {}
  template <class T>
  void array(const char* path, const T&, const char*) { paths.emplace_back(path); }
  template <class T>
  void optional_array(const char* path, const T&, const char*, int) { paths.emplace_back(path); }
  template <class T>
  void vecs(const char* path, const T&, const char*) { paths.emplace_back(path); }
  template <class T>
  void matrix(const char* path, const T&, const char*) { paths.emplace_back(path); }
  template <class T>
  void scalar(const char* path, const T&) { paths.emplace_back(path); }
  void text(const char* path, const std::string&) { paths.emplace_back(path); }
  template <class T>
  void optional_scalar(const char* path, const T&, int) { paths.emplace_back(path); }
  void optional_text(const char* path, const std::string&, int) { paths.emplace_back(path); }
};

}  // namespace

const DatasetDescription* find_dataset_description(std::string_view path) {
  const auto it = table().find(path);
  return it == table().end() ? nullptr : &it->second;
}

std::vector<std::string> checkpoint_dataset_paths() {
  const State s;
  PathCollector c;
  checkpoint_io::walk_trajectory(s, c);
  checkpoint_io::walk_provenance(s, c);
  return c.paths;
}

}  // namespace wearstep
