#pragma once
// Small builders shared by the physics tests: a State with a few spheres, a Scene without a bowl.
#include <cmath>

#include "wearstep/physics/contact_law.hpp"
#include "wearstep/shape/superquadric.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep::test {

inline void add_sphere(State& s, const Vec3& x, const Vec3& v, double radius_m, double density_kg_m3,
                       const Vec3& omega = Vec3::Zero()) {
  auto& P = s.particles;
  const std::size_t i = P.size();
  P.resize(i + 1);
  P.id[i] = static_cast<std::int64_t>(i);
  P.radius_m[i] = radius_m;
  P.mass_kg[i] = density_kg_m3 * sphere_volume_m3(radius_m);
  P.inertia_kg_m2[i] = Vec3::Constant(0.4 * P.mass_kg[i] * radius_m * radius_m);
  P.shape[i] = Vec4(radius_m, radius_m, radius_m, 2.0);
  P.x_m[i] = x;
  P.v_m_s[i] = v;
  P.omega_rad_s[i] = omega;
}

// A super-quadric particle at rest at x with orientation q (body to world).
inline void add_superquadric(State& s, const SuperQuadric& sq, const Vec3& x, const Quat& q, double density_kg_m3) {
  auto& P = s.particles;
  const std::size_t i = P.size();
  P.resize(i + 1);
  P.id[i] = static_cast<std::int64_t>(i);
  P.radius_m[i] = superquadric_bounding_radius_m(sq);
  P.mass_kg[i] = density_kg_m3 * superquadric_volume_m3(sq);
  P.inertia_kg_m2[i] = superquadric_principal_inertia_kg_m2(sq, density_kg_m3);
  P.shape[i] = Vec4(sq.a_m, sq.b_m, sq.c_m, sq.m);
  P.orientation[i] = Vec4(q.w(), q.x(), q.y(), q.z());
  P.x_m[i] = x;
}

// Floor only (no cylinder, no blade, no gravity unless set).
inline Scene floor_scene(const ContactParameters& law, double dt_s) {
  Scene sc;
  sc.dt_s = dt_s;
  sc.gravity_m_s2 = Vec3::Zero();
  sc.particle_law = law;
  sc.wall_law = law;
  sc.skin_m = 1e-3;
  sc.has_floor = true;
  sc.has_cylinder = false;
  sc.has_blade = false;
  return sc;
}

// Collision time of the undamped linear spring with reduced mass m.
inline double undamped_contact_time(double k, double m_eff) { return pi * std::sqrt(m_eff / k); }

}  // namespace wearstep::test
