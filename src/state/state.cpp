#include "wearstep/state/state.hpp"

namespace wearstep {

void ParticleArrays::resize(std::size_t n) {
  id.resize(n);
  radius_m.resize(n);
  mass_kg.resize(n);
  inertia_kg_m2.resize(n, Vec3::Zero());
  shape.resize(n, Vec4(0.0, 0.0, 0.0, 2.0));
  orientation.resize(n, Vec4(1.0, 0.0, 0.0, 0.0));
  x_m.resize(n, Vec3::Zero());
  v_m_s.resize(n, Vec3::Zero());
  omega_rad_s.resize(n, Vec3::Zero());
  force_N.resize(n, Vec3::Zero());
  torque_N_m.resize(n, Vec3::Zero());
}

void ParticleArrays::copy_row(std::size_t to, std::size_t from) {
  id[to] = id[from];
  radius_m[to] = radius_m[from];
  mass_kg[to] = mass_kg[from];
  inertia_kg_m2[to] = inertia_kg_m2[from];
  shape[to] = shape[from];
  orientation[to] = orientation[from];
  x_m[to] = x_m[from];
  v_m_s[to] = v_m_s[from];
  omega_rad_s[to] = omega_rad_s[from];
  force_N[to] = force_N[from];
  torque_N_m[to] = torque_N_m[from];
}

void Tally::resize(std::size_t n) {
  shear_energy_J.assign(n, 0.0);
  slip_energy_J.assign(n, 0.0);
  normal_impulse_N_s.assign(n, 0.0);
  sliding_distance_m.assign(n, 0.0);
  contact_time_s.assign(n, 0.0);
  contact_steps.assign(n, 0);
  contacts_started.assign(n, 0);
  shear_block_J.assign(n, 0.0);
  shear_block_sq_J2.assign(n, 0.0);
  blocks_done = 0;
  members = 0;
  member_shear_m2_J2.clear();
}

void Tally::clear() { resize(shear_energy_J.size()); }

}  // namespace wearstep
