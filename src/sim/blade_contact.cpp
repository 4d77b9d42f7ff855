#include "wearstep/sim/blade_contact.hpp"

#include <cmath>

#include "wearstep/core/error.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"

namespace wearstep {

int blade_contacts(const Scene& scene, double angle_rad, const SphereMotion& p, const BladeSlot* old_slots,
                   int n_old, BladeSlot* new_slots, BladeHit* hits, Vec3& force_N, Vec3& torque_N_m) {
  const double ca = std::cos(angle_rad), sa = std::sin(angle_rad);
  const Vec3 xb = rotate_z(p.x_m, ca, -sa);
  if (!scene.blade->may_touch(xb, p.radius_m)) return 0;
  MeshContact mc[max_blade_contacts_per_particle];
  const int found = scene.blade->find(xb, p.radius_m, mc, max_blade_contacts_per_particle);

  int match[max_blade_contacts_per_particle];
  bool used[max_blade_contacts_per_particle] = {false, false, false, false};
  for (int c = 0; c < found; ++c) {
    match[c] = -1;
    for (int o = 0; o < n_old; ++o) {
      if (!used[o] && old_slots[o].triangle == mc[c].triangle) {
        match[c] = o;
        used[o] = true;
        break;
      }
    }
  }
  for (int c = 0; c < found; ++c) {
    if (match[c] >= 0) continue;
    double best = 0.5;
    for (int o = 0; o < n_old; ++o) {
      const double d = old_slots[o].normal_b.dot(mc[c].normal);
      if (!used[o] && d > best) {
        best = d;
        match[c] = o;
      }
    }
    if (match[c] >= 0) used[match[c]] = true;
  }

  const double omega = scene.blade_omega_rad_s;
  const double dt = scene.dt_s;
  for (int c = 0; c < found; ++c) {
    const Vec3 n = rotate_z(mc[c].normal, ca, sa);
    const double overlap = mc[c].overlap_m;
    const ContactPoint cp = sphere_contact_point(p.radius_m, overlap, n, p.v_m_s, p.omega_rad_s);
    const Vec3 point = p.x_m + cp.arm;
    const Vec3 v_blade(-omega * point.y(), omega * point.x(), 0.0);  // omega z x point
    ContactInput in;
    in.overlap_m = overlap;
    in.normal = n;
    in.v_rel_m_s = cp.velocity - v_blade;
    in.v_drift_m_s = point_velocity(cp.arm, p.v_half_m_s, p.omega_half_rad_s) - v_blade;
    in.xi_m = match[c] >= 0 ? rotate_z(old_slots[match[c]].xi_b_m, ca, sa) : Vec3::Zero();
    in.m_eff_kg = p.mass_kg;
    const ContactOutput out = linear_spring_dashpot(scene.wall_law, in, dt);
    force_N += out.force_N;
    torque_N_m += cp.arm.cross(out.force_N);
    new_slots[c] = BladeSlot{mc[c].triangle, mc[c].normal, rotate_z(out.xi_m, ca, -sa)};
    // The blade feels -F at the contact point.
    const double torque_z = -(point.x() * out.force_N.y() - point.y() * out.force_N.x());
    hits[c] = BladeHit{mc[c].triangle,        match[c] < 0, out.shear_power_W * dt, out.slip_energy_J,
                       out.normal_force_N * dt, out.v_t_m_s.norm() * dt, torque_z, overlap};
  }
  return found;
}

}  // namespace wearstep
