#include "wearstep/sim/init.hpp"

#include <algorithm>
#include <cmath>

#include "wearstep/core/error.hpp"
#include "wearstep/core/random.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/sim/diagnostics.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/sim/time_step.hpp"

namespace wearstep {

void place_particles(const Case& c, State& s) {
  SplitMix64 rng{c.init.seed};
  const auto n = static_cast<std::size_t>(c.particles.count);
  auto& P = s.particles;
  P.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = c.particles.d_min_m + (c.particles.d_max_m - c.particles.d_min_m) * rng.uniform();
    const double r = 0.5 * d;
    P.id[i] = static_cast<std::int64_t>(i);
    P.radius_m[i] = r;
    P.mass_kg[i] = c.particles.density_kg_m3 * sphere_volume_m3(r);
    P.inertia_kg_m2[i] = 0.4 * P.mass_kg[i] * r * r;
  }
  // Square lattice with spacing 1.1 d_max; jitter of +-0.04 d_max keeps neighbours apart.
  const double d_max = c.particles.d_max_m;
  const double spacing = 1.1 * d_max;
  const double jitter = 0.04 * d_max;
  const double reach = 0.5 * c.bowl.diameter_m - 0.5 * d_max - jitter - 0.02 * d_max;
  const double z0 = c.blade.floor_clearance_m + c.blade.height_m + 0.6 * d_max;
  std::vector<Vec3> layer;
  const long half = static_cast<long>(std::floor(reach / spacing));
  for (long iy = -half; iy <= half; ++iy)
    for (long ix = -half; ix <= half; ++ix) {
      const double x = ix * spacing, y = iy * spacing;
      if (std::hypot(x, y) <= reach) layer.emplace_back(x, y, 0.0);
    }
  if (layer.empty()) throw Error(c.source + ": particles (d_max " + std::to_string(d_max) + " m) do not fit in the bowl");
  std::size_t placed = 0;
  for (long level = 0; placed < n; ++level) {
    // Each layer takes its sites in a random order, so a partial top layer is spread out.
    std::vector<Vec3> sites = layer;
    for (std::size_t k = sites.size(); k > 1; --k) std::swap(sites[k - 1], sites[rng.next() % k]);
    for (const Vec3& site : sites) {
      if (placed == n) break;
      const Vec3 j(jitter * (2.0 * rng.uniform() - 1.0), jitter * (2.0 * rng.uniform() - 1.0),
                   jitter * (2.0 * rng.uniform() - 1.0));
      P.x_m[placed] = site + Vec3(0.0, 0.0, z0 + level * spacing) + j;
      ++placed;
    }
  }
  s.clock.rng_state = rng.state;
}

State initialize_state(const Case& c, const std::string& case_text, const ProgressFn& progress, InitReport& report) {
  const TimeStepInfo ts = derive_time_step(c);
  State s;
  s.case_text = case_text;
  const TriangleMesh blade = build_blade_mesh(c.blade_length_m(), c.blade.thickness_m, c.blade.height_m,
                                              c.blade.floor_clearance_m, c.blade.edge_length_m);
  s.blade.V_m = blade.V_m;
  s.blade.F = blade.F;
  s.blade.V_original_m = blade.V_m;
  s.blade.angle_rad = c.blade.initial_angle_rad;
  s.tally.resize(static_cast<std::size_t>(blade.F.rows()));
  s.wear.alpha_m_per_W = c.wear.alpha_m_per_W;
  s.wear.vertex_depth_m.assign(static_cast<std::size_t>(blade.V_m.rows()), 0.0);
  s.wear.last_depth_m.assign(static_cast<std::size_t>(blade.F.rows()), 0.0);
  place_particles(c, s);

  const double dt = ts.dt_s;
  report.dt_s = dt;
  report.settle_steps = static_cast<std::int64_t>(std::ceil(c.time.settle_s / dt));
  report.warmup_steps = c.blade.rpm > 0.0
                            ? static_cast<std::int64_t>(std::llround(c.time.warmup_revolutions * 60.0 / c.blade.rpm / dt))
                            : 0;
  Scene scene = make_scene(c, s, dt);
  const double omega = scene.blade_omega_rad_s;
  scene.blade_omega_rad_s = 0.0;  // settle with the blade still
  {
    Engine engine(scene, s);
    const std::int64_t every = 2000;
    for (std::int64_t i = 0; i < report.settle_steps; ++i) {
      engine.step(s.blade.angle_rad);
      if (progress && ((i + 1) % every == 0 || i + 1 == report.settle_steps))
        progress(Progress{"settle", i + 1, report.settle_steps, 0.0, static_cast<std::int64_t>(s.particles.size())});
    }
    engine.store_histories();
  }
  scene.blade_omega_rad_s = omega;
  const double start_angle = s.blade.angle_rad;
  {
    Engine engine(scene, s);
    const std::int64_t every = 2000;
    for (std::int64_t i = 0; i < report.warmup_steps; ++i) {
      engine.step(start_angle + omega * dt * static_cast<double>(i + 1));
      if (progress && ((i + 1) % every == 0 || i + 1 == report.warmup_steps))
        progress(Progress{"warm-up", i + 1, report.warmup_steps, 0.0, static_cast<std::int64_t>(s.particles.size())});
    }
    engine.store_histories();
  }
  const std::uint64_t rng_state = s.clock.rng_state;  // after the placement draws
  s.clock = RunClock{};
  s.clock.rng_state = rng_state;
  s.clock.time_s = dt * static_cast<double>(report.settle_steps + report.warmup_steps);
  s.clock.dt_s = dt;
  s.tally.clear();
  s.series = BladeSeries{};
  report.bed_height_m = bed_height_m(s.particles, 2.0 * c.particles.d_max_m);
  report.kinetic_energy_J = kinetic_energy_J(s.particles);
  return s;
}

}  // namespace wearstep
