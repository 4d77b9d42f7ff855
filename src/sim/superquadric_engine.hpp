#pragma once
// The super-quadric engine: the same velocity-Verlet loop as for spheres, plus the orientation
// (rotation_drift / rotation_kick, physics/rotation.hpp) and shape contacts
// (contact/superquadric_contact.hpp). Each pair's force is stored in its particles' incidence
// order and summed per particle in increasing partner index, so results do not depend on the
// thread count.
//
// Angular velocity: the state holds it in the bowl frame (as for spheres); the integrator works
// with the body-frame value, converted at the start of each step. The conversion is part of
// every step, so a run split into invocations does exactly the same arithmetic.
#include <cstdint>
#include <vector>

#include "engine_parts.hpp"
#include "wearstep/physics/rotation.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep::engine {

class SuperquadricEngine final : public EngineBase {
 public:
  SuperquadricEngine(const Scene& scene, State& state);
  void time_step(double blade_angle_after_rad, bool publish_state) override;  // (always publishes)

 private:
  // Phases of a step.
  double drift_phase();   // half kick, drift and turn; returns the largest squared displacement since the rebuild
  void pair_forces();     // shape contacts of the list's pairs
  void particle_forces(double angle_rad);  // each particle's pair sum, walls and blade
  double kick_phase();    // second half kick of velocity and spin; returns the largest squared speed
  void after_rebuild() override;
  void merge_search_counters();
  // Half bowl (seam_wrap.cpp does the shared part): the half-step velocity, spin, orientation and
  // drift of a particle that crossed; the contribution marks of two swapped pair entries.
  void turn_own_records(std::size_t p) override;
  void swap_own_pair_records(std::size_t k, std::size_t k2) override;

  // Pair k = (a, b) touching with `overlap_m` along n (from b towards a), force at arms arm_a,
  // arm_b from the centres, B b's kinematics (or its image's): updates the spring and stores both
  // contributions (an image pair's reaction turned back to b; none twice to a particle touching
  // its own image).
  inline void apply_pair_law(std::size_t k, std::int32_t a, std::int32_t b, bool image, double overlap_m,
                             const Vec3& n, const Vec3& arm_a, const Vec3& arm_b, const Kinematics& B);
  inline void deactivate_pair(std::size_t k) {
    pairs_.drop_spring(k);
    contribution_on_[incidence_.slot_i[k]] = 0;
    contribution_on_[incidence_.slot_j[k]] = 0;
  }
  // The sum of the pair forces and torques on particle p, in increasing partner index.
  void gather_pair_forces(std::size_t p, Vec3& force_N, Vec3& torque_N_m) const;
  static constexpr std::size_t prefetch_ahead = 8;  // pairs ahead in the pair pass

  std::vector<SuperQuadric> shape_;
  std::vector<ShapeFactors> factors_;  // of shape_ (bounding radius and support bound: the shape alone)
  std::vector<Quat> q_;
  std::vector<Eigen::Matrix3d> rot_;  // q_ as a rotation matrix (body to world), set with q_ in the drift
  std::vector<Vec3> omega_body_;
  // This step's drift of each particle: displacement and a bound on its rotation angle (they
  // bound the change of any separation, for the certified-gap skip), side by side: the gap test
  // reads both for the second particle of a pair, in one line.
  struct alignas(32) Motion {
    Vec3 drift_m;
    double turn_rad;
  };
  std::vector<Motion> motion_;
  // Each pair's force and torque on each of its particles, in the particles' incidence order
  // (entry incidence_.slot_i[k] for particle i, slot_j[k] for j), so the per-particle sum reads
  // one contiguous run; contribution_on_ marks the entries of touching pairs.
  PairIncidence incidence_;
  std::vector<Contribution> contribution_;
  std::vector<std::uint8_t> contribution_on_;
  std::vector<Vec3> f_new_, t_new_;  // this step's forces, applied by the kick
  struct alignas(64) PaddedCounters {
    ContactCounters c;
  };
  std::vector<PaddedCounters> thread_counters_;  // one per thread, on separate cache lines
};

}  // namespace wearstep::engine
