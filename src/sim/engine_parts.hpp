#pragma once
// What the sphere and super-quadric engines share (private to src/sim): the packed kinematics a
// contact reads, the pair slots carried across neighbour-list rebuilds, the wall springs, the
// double-buffered blade slots, the wall law, and the base class that owns them and does the
// bookkeeping every time step ends with (blade tally, health check, histories).
#include <cstdint>
#include <vector>

#include "wearstep/contact/neighbour_list.hpp"
#include "wearstep/contact/shape_contact.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"
#include "wearstep/sim/blade_contact.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep::engine {

// What a contact reads of a particle, two cache lines, written by each drift: position, radius
// (super-quadrics: the bounding radius), the predicted end-of-step velocities (dashpots) and
// the half-step ones (springs, shear power). Angular velocities in the bowl frame.
struct alignas(64) Kinematics {
  Vec3 x_m;
  double radius_m;
  Vec3 v_pred_m_s, w_pred_rad_s, v_half_m_s, w_half_rad_s;
};
static_assert(sizeof(Kinematics) == 128, "two cache lines per particle");

// A contact's force and torque on one of its bodies.
struct Contribution {
  Vec3 force_N, torque_N_m;
};

// The Verlet list and what each pair carries from step to step: the tangential spring, whether
// it touched at the last step, its dashpots and, for super-quadrics, the warm start of the next
// contact search, its change over the last step and the certified gap. Kept across rebuilds
// for every pair that stays in the list.
struct PairSlots {
  PairList list;
  std::vector<Vec3> xi_m;
  std::vector<std::uint8_t> touching;
  std::vector<Dashpots> dashpots;
  std::vector<WarmStart> warm_start;              // super-quadrics only (empty for spheres)
  std::vector<Vec3> warm_start_step;              // super-quadrics only, in warm_start's frame
  std::vector<double> gap_m;                      // super-quadrics only

  std::size_t size() const { return list.size(); }
  // Pair k no longer touches: no spring.
  void drop_spring(std::size_t k) {
    touching[k] = 0;
    xi_m[k].setZero();
  }
  // Builds the list anew from the positions and carries over the data of the pairs that stay;
  // throws Error when a touching pair left the list (skin too small or step too large).
  void rebuild(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double skin_m, bool half_bowl,
               bool shapes);
  // The dashpots of every pair from the two masses.
  void set_dashpots(const std::vector<double>& mass_kg, const ContactParameters& law);
  // From / to a checkpoint's pair history (sorted by (a, b, image), as the list is).
  void load(const PairHistory& h, bool half_bowl, bool shapes);
  void store(PairHistory& h, bool shapes) const;

 private:
  // The previous list during a rebuild, kept to reuse its storage.
  PairList spare_list_;
  std::vector<Vec3> spare_xi_, spare_warm_step_;
  std::vector<WarmStart> spare_warm_;
  std::vector<double> spare_gap_;
  std::vector<std::uint8_t> spare_touching_;
};

// The floor's and the cylinder's tangential springs of each particle.
struct WallSprings {
  std::vector<Vec3> xi_floor_m, xi_cylinder_m;
  std::vector<std::uint8_t> on_floor, on_cylinder;
  void resize(std::size_t n);
};

// Blade contact slots, double-buffered: the last step's (old) are read while this step's
// (next) are written; then they swap. hits: what the tally needs of this step's contacts.
struct BladeSlots {
  std::vector<BladeSlot> slot[2];
  std::vector<std::uint8_t> count[2];
  std::vector<BladeHit> hits;
  int cur = 0;
  void resize(std::size_t n);
  BladeSlot* of(int buffer, std::size_t p) { return &slot[buffer][p * max_blade_contacts_per_particle]; }
  const BladeSlot* of(int buffer, std::size_t p) const { return &slot[buffer][p * max_blade_contacts_per_particle]; }
  BladeHit* hits_of(std::size_t p) { return &hits[p * max_blade_contacts_per_particle]; }
};

// The wall law on a particle with kinematics `kin` and mass m, touching a still wall with
// `overlap_m` along n (from the wall towards the particle) at `arm` from its centre: updates the
// spring xi, adds the force and its torque.
[[gnu::always_inline]] inline void apply_wall_law(const ContactParameters& law, double dt_s, double overlap_m, const Vec3& n,
                                                  const Vec3& arm, const Kinematics& kin, double mass_kg, Vec3& xi_m,
                                                  Vec3& force_N, Vec3& torque_N_m) {
  ContactInput in;
  in.overlap_m = overlap_m;
  in.normal = n;
  in.v_rel_m_s = point_velocity(arm, kin.v_pred_m_s, kin.w_pred_rad_s);
  in.v_drift_m_s = point_velocity(arm, kin.v_half_m_s, kin.w_half_rad_s);
  in.xi_m = xi_m;
  in.m_eff_kg = mass_kg;
  const ContactOutput out = linear_spring_dashpot(law, in, dt_s);
  xi_m = out.xi_m;
  force_N += out.force_N;
  torque_N_m += arm.cross(out.force_N);
}

// The particle law on pair slot k of `pairs` touching with `overlap_m` along n (from b towards
// a), the force at arms arm_a, arm_b from the centres of A and B: updates the spring, marks the
// pair touching, returns the law's output (the force on a).
[[gnu::always_inline]] inline ContactOutput apply_pair_law(const ContactParameters& law, double dt_s, PairSlots& pairs,
                                                           std::size_t k, double overlap_m, const Vec3& n,
                                                           const Vec3& arm_a, const Vec3& arm_b, const Kinematics& A,
                                                           const Kinematics& B) {
  ContactInput in;
  in.overlap_m = overlap_m;
  in.normal = n;
  in.v_rel_m_s = point_velocity(arm_a, A.v_pred_m_s, A.w_pred_rad_s) - point_velocity(arm_b, B.v_pred_m_s, B.w_pred_rad_s);
  in.v_drift_m_s = point_velocity(arm_a, A.v_half_m_s, A.w_half_rad_s) - point_velocity(arm_b, B.v_half_m_s, B.w_half_rad_s);
  in.xi_m = pairs.xi_m[k];
  const ContactOutput out = linear_spring_dashpot(law, pairs.dashpots[k], in, dt_s);
  pairs.xi_m[k] = out.xi_m;
  pairs.touching[k] = 1;
  return out;
}

// Counts and extremes of one thread's particle-force pass.
struct WallTally {
  std::int64_t wall = 0, blade = 0;
  int too_many_blade_contacts = 0;
  double max_wall_overlap_m = 0.0;
};

// The state both engines keep and the steps they share.
class EngineBase {
 public:
  EngineBase(const Scene& scene, State& state);
  virtual ~EngineBase() = default;
  // publish_state: Engine::time_step (wearstep/sim/engine.hpp).
  virtual void time_step(double blade_angle_after_rad, bool publish_state) = 0;
  void store_histories() const;
  double last_blade_torque_N_m() const { return blade_torque_N_m_; }
  const EngineCounters& counters() const { return counters_; }

 protected:
  // Loads the springs of the checkpoint's histories (after the first list build).
  void load_histories();
  // A new neighbour list from the state's positions, the pair data carried over; then the
  // engine's own follow-up (after_rebuild).
  void rebuild_neighbours();
  virtual void after_rebuild() {}
  // After the particle-force pass: swap the blade slot buffers, report a folded contact, add
  // the pass's counts.
  void finish_particle_forces(const WallTally& tally);
  // The blade tally of this step, serial in increasing particle order (hit_order: the particles
  // with blade contacts in that order, or null for all particles).
  void reduce_blade_tally(const std::vector<std::vector<std::int32_t>>* hit_order);
  // The health check (speed limit) and the step count.
  void finish_step(double max_speed2);
  // Half bowl: the particles that left y >= 0 re-enter by the half turn about z, with their
  // records, springs, blade slots and pair entries (seam_wrap.cpp); marks them in wrapped_.
  void wrap_across_seam();
  // An engine's own records of particle p at the crossing (after the shared ones are turned).
  virtual void turn_own_records(std::size_t /*p*/) {}
  // An engine's own pair records where two entries of a pair swap at a crossing.
  virtual void swap_own_pair_records(std::size_t /*k*/, std::size_t /*k2*/) {}

  const Scene& scene_;
  State& s_;
  // False after a step that did not publish the state's particle arrays (store_histories and
  // every other reader of them need a published step).
  bool state_published_ = true;
  std::size_t n_ = 0;
  bool shapes_ = false;  // super-quadrics: pairs carry warm starts and gaps
  PairSlots pairs_;
  std::vector<Vec3> x_at_build_;
  std::vector<Kinematics> kin_;
  WallSprings walls_;
  BladeSlots blade_;
  std::vector<std::uint8_t> wrapped_;  // half bowl: crossed the seam in this step's drift
  double blade_torque_N_m_ = 0.0;
  EngineCounters counters_;
};

}  // namespace wearstep::engine
