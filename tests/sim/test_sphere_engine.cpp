// The sphere engine's force walk against a brute-force reference: every pair of a dense cluster
// tested directly, the contact law called on its own, velocity Verlet written out again. The
// engine walks a Verlet list in per-thread ranges, keeps per-particle force sums and evaluates
// the pairs across ranges first; none of that may change a force.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "fixtures.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/sim/engine.hpp"

#include <omp.h>

using namespace wearstep;
using namespace wearstep::test;

namespace {

// A jittered 7 x 7 x 7 lattice of spheres of radius 0.9-1.1 mm at 1.9 mm spacing: most touch
// several neighbours. Random velocities and spins so that every term of the law works.
State dense_cluster(unsigned seed) {
  State s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double spacing = 1.9e-3;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 7; ++k) {
        const Vec3 x = spacing * Vec3(i, j, k) + 1e-4 * Vec3(u(rng), u(rng), u(rng));
        const Vec3 v = 0.05 * Vec3(u(rng), u(rng), u(rng));
        const Vec3 w = 50.0 * Vec3(u(rng), u(rng), u(rng));
        add_sphere(s, x, v, 1e-3 * (1.0 + 0.1 * u(rng)), 2500.0, w);
      }
  return s;
}

// Velocity Verlet as the engine integrates it, with every pair tested (no list, no ranges).
struct Reference {
  std::vector<Vec3> x, v, w, f, t;
  std::vector<double> r, m, inertia;
  std::map<std::pair<int, int>, Vec3> spring;

  explicit Reference(const State& s) {
    const auto& P = s.particles;
    x = P.x_m, v = P.v_m_s, w = P.omega_rad_s, f = P.force_N, t = P.torque_N_m, r = P.radius_m, m = P.mass_kg;
    for (const Vec3& i : P.inertia_kg_m2) inertia.push_back(i.x());
  }

  void step(const ContactParameters& law, const Vec3& g, double dt) {
    const std::size_t n = x.size();
    const double h = 0.5 * dt;
    std::vector<Vec3> v_pred(n), w_pred(n);
    for (std::size_t p = 0; p < n; ++p) {
      const Vec3 a = f[p] / m[p], alpha = t[p] / inertia[p];
      v[p] += h * a;
      w[p] += h * alpha;
      x[p] += dt * v[p];
      v_pred[p] = v[p] + h * a;
      w_pred[p] = w[p] + h * alpha;
      f[p] = m[p] * g;
      t[p] = Vec3::Zero();
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const auto key = std::make_pair(static_cast<int>(i), static_cast<int>(j));
        const Vec3 d = x[i] - x[j];
        const double dist = d.norm();
        if (!(dist < r[i] + r[j])) {
          spring.erase(key);
          continue;
        }
        const Vec3 n_ij = d / dist;
        const double overlap = r[i] + r[j] - dist;
        const Vec3 arm_i = -(r[i] - 0.5 * overlap) * n_ij, arm_j = (r[j] - 0.5 * overlap) * n_ij;
        ContactInput in;
        in.overlap_m = overlap;
        in.normal = n_ij;
        in.v_rel_m_s = (v_pred[i] + w_pred[i].cross(arm_i)) - (v_pred[j] + w_pred[j].cross(arm_j));
        in.v_drift_m_s = (v[i] + w[i].cross(arm_i)) - (v[j] + w[j].cross(arm_j));
        in.xi_m = spring.count(key) ? spring[key] : Vec3::Zero();
        in.m_eff_kg = m[i] * m[j] / (m[i] + m[j]);
        const ContactOutput out = linear_spring_dashpot(law, in, dt);
        spring[key] = out.xi_m;
        f[i] += out.force_N;
        t[i] += arm_i.cross(out.force_N);
        f[j] -= out.force_N;
        t[j] += arm_j.cross(Vec3(-out.force_N));
      }
    for (std::size_t p = 0; p < n; ++p) {
      v[p] += h * f[p] / m[p];
      w[p] += h * t[p] / inertia[p];
    }
  }
};

double largest_norm(const std::vector<Vec3>& a) {
  double big = 0.0;
  for (const Vec3& e : a) big = std::max(big, e.norm());
  return big;
}

double largest_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double big = 0.0;
  for (std::size_t p = 0; p < a.size(); ++p) big = std::max(big, (a[p] - b[p]).norm());
  return big;
}

}  // namespace

TEST_CASE("sphere force walk: forces, torques and motion match a brute-force pair sum at 1, 2 and 3 threads",
          "[physics][engine]") {
  const ContactParameters law = make_contact_law(2000.0, 2.0 / 7.0, 0.9, 0.4, 1.0);
  Scene sc = floor_scene(law, 2e-6);
  sc.has_floor = false;
  sc.gravity_m_s2 = Vec3(0.0, 0.0, -9.81);
  const int threads_before = omp_get_max_threads();
  for (int threads : {1, 2, 3}) {
    CAPTURE(threads);
    omp_set_num_threads(threads);
    State s = dense_cluster(7);
    Reference ref(s);
    Engine e(sc, s);
    std::size_t touching_pairs = 0;
    for (int i = 0; i < 5; ++i) {
      e.time_step(0.0);
      ref.step(law, sc.gravity_m_s2, sc.dt_s);
      touching_pairs = ref.spring.size();
      // Same formulas; only the order of the sums may differ from the reference's.
      const double f_scale = largest_norm(ref.f), t_scale = largest_norm(ref.t);
      CHECK(largest_difference(s.particles.force_N, ref.f) <= 1e-12 * f_scale);
      CHECK(largest_difference(s.particles.torque_N_m, ref.t) <= 1e-12 * t_scale);
      CHECK(largest_difference(s.particles.v_m_s, ref.v) <= 1e-12 * largest_norm(ref.v));
      CHECK(largest_difference(s.particles.omega_rad_s, ref.w) <= 1e-12 * largest_norm(ref.w));
      CHECK(largest_difference(s.particles.x_m, ref.x) <= 1e-15);
    }
    // A dense cluster: the test covers many contacts, and springs carried from step to step.
    CHECK(touching_pairs > 600);
    CHECK(e.counters().pair_contacts > 3000);
  }
  omp_set_num_threads(threads_before);
}

TEST_CASE("sphere engine: steps that do not publish the state change no result, and the state waits for a published step",
          "[engine][determinism]") {
  const ContactParameters law = make_contact_law(2000.0, 2.0 / 7.0, 0.9, 0.4, 1.0);
  Scene sc = floor_scene(law, 2e-6);
  sc.has_floor = false;
  sc.gravity_m_s2 = Vec3(0.0, 0.0, -9.81);
  const int threads_before = omp_get_max_threads();
  omp_set_num_threads(2);
  State every = dense_cluster(7), last_only = dense_cluster(7);
  const std::vector<Vec3> x0 = last_only.particles.x_m;
  {
    Engine a(sc, every), b(sc, last_only);
    for (int i = 0; i < 40; ++i) a.time_step(0.0, true);
    for (int i = 0; i < 39; ++i) b.time_step(0.0, false);
    // Unpublished: the state still holds the start (the engine works from its own records), and
    // storing histories now is refused rather than writing stale positions.
    CHECK(largest_difference(last_only.particles.x_m, x0) == 0.0);
    CHECK_THROWS_WITH(b.store_histories(), Catch::Contains("did not publish"));
    b.time_step(0.0, true);
    a.store_histories();
    b.store_histories();
  }
  omp_set_num_threads(threads_before);
  // The same bits as publishing every step.
  CHECK(every.particles.x_m == last_only.particles.x_m);
  CHECK(every.particles.v_m_s == last_only.particles.v_m_s);
  CHECK(every.particles.omega_rad_s == last_only.particles.omega_rad_s);
  CHECK(every.particles.force_N == last_only.particles.force_N);
  CHECK(every.particles.torque_N_m == last_only.particles.torque_N_m);
  CHECK(every.pair_history.xi_m == last_only.pair_history.xi_m);
  CHECK(largest_difference(every.particles.x_m, x0) > 0.0);
}
