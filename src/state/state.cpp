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
}

void Tally::clear() { resize(shear_energy_J.size()); }

}  // namespace wearstep
