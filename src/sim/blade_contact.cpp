#include "wearstep/sim/blade_contact.hpp"

#include <cmath>

#include "wearstep/core/error.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"

namespace wearstep {

namespace {

// One detected blade contact, before history and law: owner triangle, normal in the blade
// frame, lever arm from the particle centre in the bowl frame.
struct Found {
  std::int32_t triangle;
  Vec3 normal_b;
  Vec3 arm_m;
  double overlap_m;
};

// History inheritance, the wall law and the tally record for the found contacts (shared by
// spheres and super-quadrics).
int apply_blade_contacts(const Scene& scene, double ca, double sa, const Found* mc, int found, const Vec3& x_m,
                         const Vec3& v_m_s, const Vec3& omega_rad_s, const Vec3& v_half_m_s,
                         const Vec3& omega_half_rad_s, double mass_kg, const BladeSlot* old_slots, int n_old,
                         BladeSlot* new_slots, BladeHit* hits, Vec3& force_N, Vec3& torque_N_m) {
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
      const double d = old_slots[o].normal_b.dot(mc[c].normal_b);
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
    const Vec3 n = rotate_z(mc[c].normal_b, ca, sa);
    const double overlap = mc[c].overlap_m;
    const Vec3& arm = mc[c].arm_m;
    const Vec3 point = x_m + arm;
    const Vec3 v_blade(-omega * point.y(), omega * point.x(), 0.0);  // omega z x point
    ContactInput in;
    in.overlap_m = overlap;
    in.normal = n;
    in.v_rel_m_s = point_velocity(arm, v_m_s, omega_rad_s) - v_blade;
    in.v_drift_m_s = point_velocity(arm, v_half_m_s, omega_half_rad_s) - v_blade;
    in.xi_m = match[c] >= 0 ? rotate_z(old_slots[match[c]].xi_b_m, ca, sa) : Vec3::Zero();
    in.m_eff_kg = mass_kg;
    const ContactOutput out = linear_spring_dashpot(scene.wall_law, in, dt);
    force_N += out.force_N;
    torque_N_m += arm.cross(out.force_N);
    new_slots[c] = BladeSlot{mc[c].triangle, mc[c].normal_b, rotate_z(out.xi_m, ca, -sa)};
    // The blade feels -F at the contact point.
    const double torque_z = -(point.x() * out.force_N.y() - point.y() * out.force_N.x());
    hits[c] = BladeHit{mc[c].triangle,        match[c] < 0, out.shear_power_W * dt, out.slip_energy_J,
                       out.normal_force_N * dt, out.v_t_m_s.norm() * dt, torque_z, overlap};
  }
  return found;
}

}  // namespace

int blade_contacts(const Scene& scene, const BladePose& pose, const SphereMotion& p, const BladeSlot* old_slots,
                   int n_old, BladeSlot* new_slots, BladeHit* hits, Vec3& force_N, Vec3& torque_N_m) {
  const double ca = pose.cos, sa = pose.sin;
  const Vec3 xb = rotate_z(p.x_m, ca, -sa);
  if (!scene.blade->may_touch(xb, p.radius_m)) return 0;
  MeshContact mc[max_blade_contacts_per_particle];
  const int found = scene.blade->find(xb, p.radius_m, mc, max_blade_contacts_per_particle);
  Found f[max_blade_contacts_per_particle];
  for (int c = 0; c < found; ++c) {
    // The sphere's contact point sits in the middle of the overlap.
    const Vec3 n = rotate_z(mc[c].normal, ca, sa);
    f[c] = Found{mc[c].triangle, mc[c].normal, Vec3(-(p.radius_m - 0.5 * mc[c].overlap_m) * n), mc[c].overlap_m};
  }
  return apply_blade_contacts(scene, ca, sa, f, found, p.x_m, p.v_m_s, p.omega_rad_s, p.v_half_m_s,
                              p.omega_half_rad_s, p.mass_kg, old_slots, n_old, new_slots, hits, force_N, torque_N_m);
}

int blade_contacts_superquadric(const Scene& scene, const BladePose& pose, const SuperQuadric& shape, const ShapeMotion& p,
                                const BladeSlot* old_slots, int n_old, BladeSlot* new_slots, BladeHit* hits,
                                Vec3& force_N, Vec3& torque_N_m, ContactCounters& counters,
                                const ShapeFactors* factors) {
  const double ca = pose.cos, sa = pose.sin;
  const Vec3 xb = rotate_z(p.x_m, ca, -sa);
  if (!scene.blade->may_touch(xb, p.bounding_radius_m)) return 0;
  constexpr int max_candidates = 256;
  std::int32_t cand[max_candidates];
  const int n_cand = scene.blade->candidates(xb, p.bounding_radius_m, cand, max_candidates);
  if (n_cand == 0) return 0;
  // Orientation in the blade frame: Rz(-angle) * q.
  const Quat qb = pose.to_blade * p.q;
  SuperquadricMeshContact mc[max_blade_contacts_per_particle];
  const int found = superquadric_mesh_contacts(shape, xb, qb, scene.blade->V(), scene.blade->F(), *scene.blade_adjacency,
                                               cand, n_cand, mc, max_blade_contacts_per_particle, scene.sq_options,
                                               &counters, factors);
  Found f[max_blade_contacts_per_particle];
  for (int c = 0; c < found; ++c) {
    const ShapeContact& k = mc[c].contact;
    f[c] = Found{mc[c].triangle, k.normal, Vec3(rotate_z(k.point_m, ca, sa) - p.x_m), k.overlap_m};
  }
  return apply_blade_contacts(scene, ca, sa, f, found, p.x_m, p.v_m_s, p.omega_rad_s, p.v_half_m_s,
                              p.omega_half_rad_s, p.mass_kg, old_slots, n_old, new_slots, hits, force_N, torque_N_m);
}

}  // namespace wearstep
