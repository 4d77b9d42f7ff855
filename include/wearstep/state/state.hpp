#pragma once
// Everything that decides the future trajectory of a run, plus provenance. The checkpoint
// schema (docs/checkpoint.md) is written from and read into exactly this struct.
#include <cstdint>
#include <string>
#include <vector>

#include "wearstep/core/contact_counters.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep {

// Particle state as a structure of arrays, indexed 0..n-1. `id` is the stable identity used
// by contact histories; in this version particles are never reordered, so id[i] == i.
// Shapes: spheres (shape (r, r, r, 2), orientation identity and never integrated: a sphere's
// orientation does not act on anything) or super-quadrics |x/a|^m + |y/b|^m + |z/c|^m = 1 in
// the body frame (shape (a, b, c, m)), turned by `orientation` (body -> bowl frame).
struct ParticleArrays {
  std::vector<std::int64_t> id;
  std::vector<double> radius_m;        // sphere radius; super-quadric: bounding radius (neighbour search)
  std::vector<double> mass_kg;
  std::vector<Vec3> inertia_kg_m2;     // principal moments, body frame (sphere: 2/5 m r^2 on each axis)
  std::vector<Vec4> shape;             // (a_m, b_m, c_m, m): half-extents and blockiness
  std::vector<Vec4> orientation;       // unit quaternion (w, x, y, z), body -> bowl frame
  std::vector<Vec3> x_m;               // centre position, bowl frame
  std::vector<Vec3> v_m_s;             // velocity
  std::vector<Vec3> omega_rad_s;       // angular velocity, bowl frame
  std::vector<Vec3> force_N;           // total force of the last force evaluation (velocity Verlet carries it)
  std::vector<Vec3> torque_N_m;        // total torque of the last force evaluation

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n);
  // Row `from` (every array) copied onto row `to`.
  void copy_row(std::size_t to, std::size_t from);
};

// The shape and orientation of particle i as the contact code takes them.
inline SuperQuadric particle_shape(const ParticleArrays& p, std::size_t i) {
  const Vec4& s = p.shape[i];
  return SuperQuadric{s[0], s[1], s[2], s[3]};
}
inline Quat particle_orientation(const ParticleArrays& p, std::size_t i) {
  const Vec4& o = p.orientation[i];
  return Quat(o[0], o[1], o[2], o[3]);
}

// Tangential-spring histories of particle-particle contacts, sorted by (id_a, id_b, image),
// id_a < id_b, or id_a <= id_b for an image pair.
struct PairHistory {
  std::vector<std::int64_t> id_a, id_b;
  std::vector<Vec3> xi_m;              // tangential spring displacement, bowl frame (at particle a)
  // Super-quadric pairs: the contact normal of the last step (unit) in the body frame named by
  // warm_start_frame, the warm start of the next contact search (zero for spheres and when
  // there is none). Part of the state: a restart must search from the same start to land on the
  // same bits.
  std::vector<Vec3> warm_start;
  // The body whose frame warm_start (and warm_start_step) is kept in: 0 particle a, 1 particle b
  // (WarmStartFrame, contact/shape_contact.hpp).
  std::vector<std::int32_t> warm_start_frame;
  // Super-quadric pairs that touched at the last two steps: the change of warm_start over the
  // last step in the same frame (warm_start_step, contact/superquadric_pair.hpp), from which the next search
  // starts further on; zero otherwise. Part of the state for the same reason as warm_start.
  std::vector<Vec3> warm_start_step;
  // Super-quadric pairs: a certified lower bound of their separation (m; 0 when touching or
  // unknown). The search is skipped while the pair's motion since the bound was proven cannot
  // have closed it; part of the state for the same reason as warm_start.
  std::vector<double> gap_m;
  // Half bowl (bowl.symmetry = half): 1 when the contact is particle a with the image of b
  // across the periodic seam (neighbour_list.hpp); empty or all zero in a full bowl.
  std::vector<std::int32_t> image;
  std::size_t size() const { return id_a.size(); }
};

// Histories of particle-wall contacts, sorted by (particle id, wall, triangle).
enum class WallKind : std::int32_t { floor = 0, cylinder = 1, blade = 2 };
struct WallHistory {
  std::vector<std::int64_t> particle_id;
  std::vector<std::int32_t> wall;      // WallKind
  std::vector<std::int32_t> triangle;  // blade triangle owning the contact; -1 for floor/cylinder
  std::vector<Vec3> normal;            // contact normal (bowl frame for floor/cylinder, blade frame for blade)
  std::vector<Vec3> xi_m;              // tangential spring (same frame as normal)
  std::size_t size() const { return particle_id.size(); }
};

// The blade: triangle mesh in its own frame (origin on the bowl axis at floor level, blade
// length along x, thickness along y, z up), and its angle about +z.
struct BladeState {
  MatrixX3d V_m;                       // current (worn) vertices
  MatrixX3i F;                         // triangles, outward counter-clockwise
  MatrixX3d V_original_m;              // vertices of the unworn blade (same F)
  double angle_rad = 0.0;              // current angle: bowl-frame position = Rz(angle) * blade-frame position
};

// Per-triangle tallies accumulated over the current window, in the blade frame.
struct Tally {
  std::vector<double> shear_energy_J;      // sum |F_t . v_t| dt (paper eq 5)
  std::vector<double> slip_energy_J;       // energy dissipated at the Coulomb cap
  std::vector<double> normal_impulse_N_s;  // sum F_n dt   (-> mean pressure)
  std::vector<double> sliding_distance_m;  // sum |v_t| dt (-> mean sliding speed with contact_time_s)
  std::vector<double> contact_time_s;      // sum dt over contact steps
  std::vector<std::int64_t> contact_steps; // number of (contact, step) pairs
  std::vector<std::int64_t> contacts_started; // contacts that began on this triangle
  // Statistics of the shear energy over equal blocks of the window (tally_blocks per window),
  // for the standard error of S_E: the energy of the block in progress, and the sum of the
  // squared energies of the blocks done.
  std::vector<double> shear_block_J;
  std::vector<double> shear_block_sq_J2;
  std::int64_t blocks_done = 0;
  // A tally pooled from an ensemble's members (wearstep erode, run/pool_members.hpp): how many
  // member windows it sums (0: the tally of one window, as step and flow leave it), and the sum
  // over members of the squared deviation of each member's shear energy from the members' mean
  // (accumulated as in Welford's method, which keeps nearly equal members exact), for the
  // standard error from the spread between members (empty or zero unless members >= 2).
  std::int64_t members = 0;
  std::vector<double> member_shear_m2_J2;
  void resize(std::size_t n_triangles);
  void clear();
};

// Super-quadric contact detection over the current window (all contacts: pairs, walls, blade),
// accumulated across invocations of a split window; reset when a window starts.
using ContactStats = ContactCounters;

// Blade torque and power samples over the window (for inspect and plots).
struct BladeSeries {
  std::vector<double> time_s;
  std::vector<double> torque_N_m;      // torque the particles exert on the blade about +z (resisting: < 0)
  std::vector<double> power_W;         // power the blade puts into the particles (= -torque * omega)
};

// The run clock and window bookkeeping.
struct RunClock {
  std::int64_t windows_done = 0;         // completed wear windows (checkpoint step-NNN)
  double time_s = 0.0;                 // simulated time since the start of init
  double dt_s = 0.0;                   // time step used inside this window
  std::int64_t window_steps_total = 0; // time steps in one window
  std::int64_t window_steps_done = 0;  // time steps done in the current window (0 = at window start)
  double window_start_time_s = 0.0;
  double window_start_angle_rad = 0.0; // blade angle at window start; angle = start + omega * done * dt
  double blade_energy_J = 0.0;         // energy the blade put into the particles so far in this window
  double torque_impulse_N_m_s = 0.0;   // integral of blade torque over the window so far
  std::uint64_t rng_state = 0;         // random generator state (splitmix64), for reproducible draws
};

// Wear bookkeeping over the lifespan: the coefficient in use and one row per erosion.
struct WearState {
  double alpha_m_per_W = 0.0;              // W_E = alpha S_E; 0 until set (given or calibrated)
  std::int32_t alpha_calibrated = 0;       // 1: alpha was calibrated on the first window
  double alpha_m3_per_W = 0.0;             // wear.law = per_area: W_E = alpha_A S_E / A_E; 0 until set
  // Where the coefficient was calibrated (either law): the triangle at the calibration statistic
  // and the relative standard error of its (disc's) shear energy; 0 and 0 when not calibrated.
  std::int32_t calibration_triangle = 0;
  double calibration_relative_error = 0.0;
  std::vector<double> vertex_depth_m;      // cumulative wear depth per vertex: distance to the original surface
  std::vector<double> last_depth_m;        // W_E of the last erosion, per triangle
  // History, one row per erosion (step index after the window).
  std::vector<std::int64_t> window;
  std::vector<double> volume_m3;           // blade volume after the erosion
  std::vector<double> volume_lost_m3;      // volume before - after
  std::vector<double> expected_loss_m3;    // sum_E W_E A_E
  std::vector<double> max_depth_m;         // largest cumulative vertex depth
  std::vector<Vec3> max_depth_at_m;        // where (blade frame)
  std::vector<double> blade_power_W;       // mean blade power over the window
  std::vector<std::int32_t> substeps;
  std::vector<double> max_node_motion_m;   // largest vertex displacement of the erosion
};

struct Provenance {
  std::string code_version;
  std::int32_t threads = 0;
  double wall_time_s = 0.0;
  std::string parent_hash;             // content hash of the checkpoint this one continues ("" for init)
  std::string host;
  std::string created_utc;
  std::string command;                 // the command line that produced the file
  // Ancestors back to step 0, oldest first, one line each: "<content hash> <command>".
  // The parent is the last line.
  std::string lineage;
  // Fingerprint of the checkpoint the window in progress (or just completed) started from,
  // blind to what an ensemble's members change (particle velocities, time.window_revolutions):
  // members of one window carry the same key (window_start_key, io/checkpoint.hpp). Empty
  // when unknown (files older than format 6).
  std::string window_start_key;
  // wearstep erode of several members: one line per member pooled, first member (whose
  // particles carry on) first: "<content hash> <command>". Empty otherwise.
  std::string members;
};

struct State {
  std::string case_text;               // resolved case (case_to_ini)
  ParticleArrays particles;
  PairHistory pair_history;
  WallHistory wall_history;
  BladeState blade;
  Tally tally;
  BladeSeries series;
  WearState wear;
  RunClock clock;
  ContactStats contact_stats;
  Provenance provenance;               // never decides the trajectory
};

}  // namespace wearstep
