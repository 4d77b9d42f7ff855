#include "wearstep/sim/scene.hpp"

#include <algorithm>
#include <cmath>

#include "wearstep/io/case.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep {

Scene make_scene(const Case& c, const State& s, double dt_s) {
  Scene scene;
  scene.dt_s = dt_s;
  scene.gravity_m_s2 = Vec3(0.0, 0.0, -c.gravity_m_s2);
  const auto& k = c.contact;
  scene.particle_law = make_contact_law(k.k_n_N_per_m, k.kt_over_kn, k.restitution, k.friction, k.tangential_damping);
  scene.wall_law = make_contact_law(k.k_n_N_per_m, k.kt_over_kn, k.wall_restitution, k.wall_friction, k.tangential_damping);
  scene.skin_m = c.skin_fraction * c.particles.d_max_m;
  scene.bowl_radius_m = 0.5 * c.bowl.diameter_m;
  scene.blade_omega_rad_s = c.blade_omega_rad_s();
  double r_max = 0.5 * c.particles.d_max_m;
  for (double r : s.particles.radius_m) r_max = std::max(r_max, r);
  // Ten times the fastest speed the scene can produce: the blade tip, or a fall through the
  // bowl's diameter.
  const double tip_m_s = scene.blade_omega_rad_s * 0.5 * c.blade_length_m();
  scene.speed_limit_m_s = 10.0 * (tip_m_s + std::sqrt(2.0 * c.gravity_m_s2 * c.bowl.diameter_m));
  scene.has_blade = s.blade.F.rows() > 0;
  if (scene.has_blade) scene.blade = std::make_shared<SphereMeshContacts>(s.blade.V_m, s.blade.F, r_max);
  scene.superquadric = c.particles.superquadric();
  scene.sq_options.tolerance = c.superquadric.tolerance;
  scene.sq_options.max_iterations = static_cast<int>(c.superquadric.max_iterations);
  scene.sq_options.max_fallback_iterations = static_cast<int>(c.superquadric.fallback_max_iterations);
  scene.sq_max_failure_rate = c.superquadric.max_failure_rate;
  if (scene.has_blade && scene.superquadric)
    scene.blade_adjacency = std::make_shared<MeshAdjacency>(build_mesh_adjacency(s.blade.V_m, s.blade.F));
  return scene;
}

}  // namespace wearstep
