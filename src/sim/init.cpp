#include "wearstep/sim/init.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "wearstep/core/error.hpp"
#include "wearstep/core/random.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/shape/superquadric.hpp"
#include "wearstep/sim/diagnostics.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/sim/time_step.hpp"

namespace wearstep {

namespace {
// Interleaves the low 21 bits of x, y and z: the Z-order (Morton) key of a cell.
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
std::uint64_t morton3(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}
}  // namespace

void place_particles(const Case& c, State& s) {
  SplitMix64 rng{c.init.seed};
  // A half bowl holds half the particles (the other half are their mirror images).
  const auto n = static_cast<std::size_t>(c.bowl.half() ? (c.particles.count + 1) / 2 : c.particles.count);
  auto& P = s.particles;
  P.resize(n);
  const ParticleSpec& ps = c.particles;
  const auto draw = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  // Lattice spacing: the largest diameter, or for super-quadrics the largest bounding sphere.
  double d_max = ps.d_max_m;
  if (ps.superquadric()) d_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = draw(ps.d_min_m, ps.d_max_m);
    P.id[i] = static_cast<std::int64_t>(i);
    if (!ps.superquadric()) {
      const double r = 0.5 * d;
      P.radius_m[i] = r;
      P.mass_kg[i] = ps.density_kg_m3 * sphere_volume_m3(r);
      P.inertia_kg_m2[i] = Vec3::Constant(0.4 * P.mass_kg[i] * r * r);
      P.shape[i] = Vec4(r, r, r, 2.0);
      continue;
    }
    // d is the equivalent-volume diameter; shape, then a uniformly random orientation
    // (Shoemake's method: three uniforms give a uniform unit quaternion).
    const double m = draw(ps.blockiness_min, ps.blockiness_max);
    const double b_over_a = draw(ps.aspect_b_min, ps.aspect_b_max);
    const double c_over_a = draw(ps.aspect_c_min, ps.aspect_c_max);
    const SuperQuadric sq = superquadric_from_equivalent_diameter(d, b_over_a, c_over_a, m);
    P.radius_m[i] = superquadric_bounding_radius_m(sq);
    P.mass_kg[i] = ps.density_kg_m3 * superquadric_volume_m3(sq);
    P.inertia_kg_m2[i] = superquadric_principal_inertia_kg_m2(sq, ps.density_kg_m3);
    P.shape[i] = Vec4(sq.a_m, sq.b_m, sq.c_m, sq.m);
    const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
    const double s1 = std::sqrt(1.0 - u1), s2 = std::sqrt(u1);
    P.orientation[i] = Vec4(s2 * std::cos(2.0 * pi * u3), s1 * std::sin(2.0 * pi * u2), s1 * std::cos(2.0 * pi * u2),
                            s2 * std::sin(2.0 * pi * u3));
    P.orientation[i].normalize();
    d_max = std::max(d_max, 2.0 * P.radius_m[i]);
  }
  // Square lattice with spacing 1.1 d_max; jitter of +-0.04 d_max keeps neighbours apart.
  const double spacing = 1.1 * d_max;
  const double jitter = 0.04 * d_max;
  const double reach = 0.5 * c.bowl.diameter_m - 0.5 * d_max - jitter - 0.02 * d_max;
  const double z0 = c.blade.floor_clearance_m + c.blade.height_m + 0.6 * d_max;
  std::vector<Vec3> layer;
  const long half = static_cast<long>(std::floor(reach / spacing));
  for (long iy = -half; iy <= half; ++iy)
    for (long ix = -half; ix <= half; ++ix) {
      const double x = ix * spacing, y = iy * spacing;
      // Half bowl: the sites of y > 0, and of the x > 0 half of the row y = 0 (the mirrors of the
      // others; the centre would be its own mirror).
      if (c.bowl.half() && !(iy > 0 || (iy == 0 && ix > 0))) continue;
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
  // Number the particles along a Z-order (Morton) curve of their lattice cells, so that
  // neighbours in space are mostly neighbours in memory: the force loops then stream through
  // the arrays instead of jumping (ids equal indices, so this order is kept for the whole run).
  std::vector<std::pair<std::uint64_t, std::size_t>> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto cell = [&](int a, double lo) {
      return static_cast<std::uint64_t>(std::max(0.0, std::floor((P.x_m[i][a] - lo) / spacing + 0.5)));
    };
    key[i] = {morton3(cell(0, -reach - spacing), cell(1, -reach - spacing), cell(2, z0 - spacing)), i};
  }
  std::sort(key.begin(), key.end());
  std::vector<Vec3> sorted(n);
  for (std::size_t i = 0; i < n; ++i) sorted[i] = P.x_m[key[i].second];
  P.x_m = std::move(sorted);
  s.clock.rng_state = rng.state;
}

State initialize_state(const Case& c, const std::string& case_text, const ProgressFn& progress, InitReport& report) {
  return initialize_state(c, derive_time_step(c), case_text, progress, report);
}

State initialize_state(const Case& c, const TimeStepInfo& ts, const std::string& case_text, const ProgressFn& progress,
                       InitReport& report) {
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
  const std::int64_t every = 2000;
  std::int64_t settled = 0;
  if (scene.superquadric && c.time.proxy_settle_s > 0.0) {
    // The first part of the settle with every super-quadric replaced by its bounding sphere
    // (radius_m; the real mass and the largest principal inertia), orientations frozen: the
    // sphere path is far cheaper. Each super-quadric lies inside its sphere, so the swap back
    // creates no new overlap; the bed is looser than a super-quadric bed, and the rest of the
    // settle lets it compact. Springs of the proxy contacts are dropped at the swap, and so is
    // the proxies' spin (a rolling sphere's spin is not the shape's).
    report.proxy_settle_steps = std::min<std::int64_t>(
        report.settle_steps, static_cast<std::int64_t>(std::ceil(c.time.proxy_settle_s / dt)));
    Scene proxy = scene;
    proxy.superquadric = false;
    auto& P = s.particles;
    std::vector<Vec3> inertia = P.inertia_kg_m2;
    for (auto& I : P.inertia_kg_m2) I = Vec3::Constant(I.maxCoeff());
    {
      Engine engine(proxy, s);
      if (progress) progress(Progress{"settle as spheres", 0, report.proxy_settle_steps, 0.0, static_cast<std::int64_t>(P.size())});
      for (; settled < report.proxy_settle_steps; ++settled) {
        engine.time_step(s.blade.angle_rad, settled + 1 == report.proxy_settle_steps);
        if (progress && ((settled + 1) % every == 0 || settled + 1 == report.proxy_settle_steps))
          progress(Progress{"settle as spheres", settled + 1, report.proxy_settle_steps, 0.0,
                            static_cast<std::int64_t>(P.size())});
      }
    }
    P.inertia_kg_m2 = std::move(inertia);
    for (std::size_t p = 0; p < P.size(); ++p) {
      P.omega_rad_s[p].setZero();
      P.torque_N_m[p].setZero();
    }
    s.pair_history = PairHistory{};
    s.wall_history = WallHistory{};
  }
  {
    Engine engine(scene, s);
    if (progress)
      progress(Progress{"settle", 0, report.settle_steps - settled, 0.0, static_cast<std::int64_t>(s.particles.size())});
    for (std::int64_t i = settled; i < report.settle_steps; ++i) {
      engine.time_step(s.blade.angle_rad, i + 1 == report.settle_steps);
      if (progress && ((i + 1) % every == 0 || i + 1 == report.settle_steps))
        progress(Progress{"settle", i + 1 - settled, report.settle_steps - settled, 0.0,
                          static_cast<std::int64_t>(s.particles.size())});
    }
    engine.store_histories();
  }
  scene.blade_omega_rad_s = omega;
  const double start_angle = s.blade.angle_rad;
  {
    Engine engine(scene, s);
    if (progress) progress(Progress{"warm-up", 0, report.warmup_steps, 0.0, static_cast<std::int64_t>(s.particles.size())});
    for (std::int64_t i = 0; i < report.warmup_steps; ++i) {
      engine.time_step(blade_angle_after_rad(start_angle, omega, dt, i + 1), i + 1 == report.warmup_steps);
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
