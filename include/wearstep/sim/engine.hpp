#pragma once
// The DEM engine: owns the working arrays (Verlet list, per-contact forces, contact slots) for a
// State and advances it one time step at a time with velocity Verlet.
#include <array>
#include <cstdint>
#include <vector>

#include "wearstep/contact/neighbour_list.hpp"
#include "wearstep/contact/sphere_mesh.hpp"
#include "wearstep/sim/blade_contact.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep {

struct EngineCounters {
  std::int64_t steps = 0;
  std::int64_t pair_contacts = 0;      // (pair contact, step) evaluations
  std::int64_t wall_contacts = 0;      // floor + cylinder + blade evaluations
  std::int64_t blade_contacts = 0;
  std::int64_t neighbour_rebuilds = 0;
  // Largest values seen, for the health checks of a window.
  double max_speed_m_s = 0.0;
  double max_overlap_particle_m = 0.0;
  double max_overlap_wall_m = 0.0;     // floor and cylinder
  double max_overlap_blade_m = 0.0;
  // Super-quadric contact detection (zero for spheres).
  ContactCounters shape;
};

class Engine {
 public:
  // Reads particles, histories and blade angle from `state`; `state` must outlive the engine.
  Engine(const Scene& scene, State& state);

  // Advances one time step; the blade moves to `blade_angle_after_rad` during it. Blade contact
  // tallies go to state.tally, blade torque of this step to last_blade_torque_N_m().
  void step(double blade_angle_after_rad);

  // Writes the contact histories back into state.pair_history / state.wall_history.
  void store_histories() const;

  double last_blade_torque_N_m() const { return blade_torque_N_m_; }
  const EngineCounters& counters() const { return counters_; }

 private:
  void rebuild_neighbours();
  void compute_pair_forces();
  void compute_particle_forces(double angle_rad);
  void reduce_blade_tally();
  // Super-quadric path: orientation integration and shape contacts.
  void step_superquadric(double blade_angle_after_rad);
  void compute_pair_forces_sq();
  void compute_particle_forces_sq(double angle_rad);
  void finish_step(double max_speed2);  // health check and step count
  // Sum of the pair forces and torques on particle p, in increasing partner index.
  void gather_pair_forces(std::size_t p, Vec3& force_N, Vec3& torque_N_m) const;
  // After the per-particle force loop: swap the blade slot buffers, report a folded contact,
  // and add the loop's counts.
  void finish_particle_forces(int nxt, bool too_many_blade_contacts, double max_wall_overlap_m,
                              std::int64_t wall_count, std::int64_t blade_count);

  const Scene& scene_;
  State& s_;
  std::size_t n_ = 0;

  std::vector<Vec3> v_pred_, w_pred_, f_new_, t_new_;
  // Verlet list with per-pair data aligned to it.
  PairList pairs_;
  PairIncidence incidence_;
  std::vector<Vec3> x_at_build_;
  std::vector<Vec3> pair_xi_, pair_force_, pair_torque_i_, pair_torque_j_;
  std::vector<std::uint8_t> pair_active_;
  std::vector<Vec3> pair_warm_;          // super-quadric pairs: warm start (normal in i's body frame)
  // Super-quadric particles: shapes, orientations and body-frame angular velocities in flight.
  bool sq_ = false;
  std::vector<SuperQuadric> shape_;
  std::vector<Quat> q_;
  std::vector<Vec3> omega_body_;
  std::vector<Vec3> w_half_;
  struct alignas(64) PaddedCounters {
    ContactCounters c;
  };
  std::vector<PaddedCounters> thread_counters_;  // one per thread, on separate cache lines
  // Walls.
  std::vector<Vec3> xi_floor_, xi_cyl_;
  std::vector<std::uint8_t> floor_active_, cyl_active_;
  // Blade contact slots, double-buffered (old = previous step).
  std::vector<BladeSlot> slot_[2];
  std::vector<std::uint8_t> slot_count_[2];
  int cur_ = 0;
  std::vector<BladeHit> hits_;  // n * max_blade_contacts_per_particle, counts in slot_count_[cur_]
  double blade_torque_N_m_ = 0.0;
  EngineCounters counters_;
};

}  // namespace wearstep
