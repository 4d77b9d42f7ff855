#pragma once
// Contacts of one sphere with the turning blade in one time step: detection in the blade frame,
// history inheritance, the contact law, and what the tally needs. Used by the engine for every
// particle near the blade; a free function so tests can drive it with prescribed motion.
#include <cmath>
#include <cstdint>

#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/sim/scene.hpp"

namespace wearstep {

inline constexpr int max_blade_contacts_per_particle = 4;

struct BladeSlot {          // one blade contact's history, kept from step to step
  std::int32_t triangle;
  Vec3 normal_b;            // blade frame
  Vec3 xi_b_m;              // tangential spring, blade frame
};

struct BladeHit {           // one blade contact of one step, for the serial tally pass
  std::int32_t triangle;
  bool started;             // no history was inherited: a new contact
  double shear_J;           // |F_t . v_t| dt
  double slip_J;            // dissipated at the Coulomb cap
  double normal_impulse_N_s;
  double sliding_m;         // |v_t| dt
  double torque_z_N_m;      // torque the particle exerts on the blade about +z
  double overlap_m;
};

// The blade's rotation in one time step, computed once per step rather than per particle.
struct BladePose {
  double cos = 1.0, sin = 0.0;       // of the blade angle
  Quat to_blade = Quat::Identity();  // bowl frame -> blade frame, Rz(-angle)
  static BladePose at(double angle_rad) {
    return BladePose{std::cos(angle_rad), std::sin(angle_rad), Quat(Eigen::AngleAxisd(-angle_rad, Vec3::UnitZ()))};
  }
};

struct SphereMotion {       // the particle, bowl frame
  Vec3 x_m;
  Vec3 v_m_s, omega_rad_s;               // predicted end-of-step velocities (dashpots)
  Vec3 v_half_m_s, omega_half_rad_s;     // half-step velocities (spring increment, shear power)
  double radius_m, mass_kg;
};

struct ShapeMotion {        // a super-quadric particle, bowl frame
  Vec3 x_m;
  Quat q;                                // body -> bowl frame
  Vec3 v_m_s, omega_rad_s;               // predicted end-of-step velocities (dashpots)
  Vec3 v_half_m_s, omega_half_rad_s;     // half-step velocities
  double bounding_radius_m, mass_kg;
};

// Finds the sphere's blade contacts with the blade at `pose`, inherits springs from
// `old_slots` (same owning triangle first, else the closest normal with cos > 0.5, so a particle
// sliding across the triangles of one face keeps its spring), applies the wall law, and writes
// new_slots/hits (n of each, returned). Adds the contact forces and torques to force/torque.
// Throws Error when more than max_blade_contacts_per_particle contacts are found.
int blade_contacts(const Scene& scene, const BladePose& pose, const SphereMotion& p, const BladeSlot* old_slots,
                   int n_old, BladeSlot* new_slots, BladeHit* hits, Vec3& force_N, Vec3& torque_N_m);

// The same for a super-quadric: candidates from the blade's grid within the bounding radius,
// contacts by superquadric_mesh_contacts (one per flat face, edge or corner), the contact point
// where it reports it. Counts its narrow-phase calls in `counters`.
int blade_contacts_superquadric(const Scene& scene, const BladePose& pose, const SuperQuadric& shape, const ShapeMotion& p,
                                const BladeSlot* old_slots, int n_old, BladeSlot* new_slots, BladeHit* hits,
                                Vec3& force_N, Vec3& torque_N_m, ContactCounters& counters,
                                const ShapeFactors* factors = nullptr);

}  // namespace wearstep
