// Super-quadric pair search on synthetic touching pairs: time per search, cold (no warm start)
// and warm-started (the pair moved slightly after the cold search), for sphere-like and blocky
// shapes, with the sphere-sphere overlap as the floor.
//
//   build/wearstep_sq_pair_timing [PAIRS=20000] [SEED=21]
//
// Each set draws PAIRS pairs of one shape (A with half-extents (1, s, s), B 0.9 times that,
// blockiness m) at random orientations, brings them to an overlap of about 1e-3 of a, and
// prints ns per search, mean Newton iterations, fallback rate, failures and how many touch.
// Unlike bench/sq_search_bench.cpp it needs no checkpoint; the engine's pairs are there.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "superquadric_fixtures.hpp"  // tests/support: random orientations and the Pair record
#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/shape/superquadric.hpp"

using namespace wearstep;
using wearstep::sq_test::Pair;
using wearstep::sq_test::random_quat;
using wearstep::sq_test::random_unit;

namespace {

void time_set(std::mt19937_64& rng, int n, double m, double aspect) {
  std::vector<Pair> ps(static_cast<std::size_t>(n));
  for (auto& p : ps) {
    p.A = SuperQuadric{1.0, aspect, aspect, m};
    p.B = SuperQuadric{0.9, 0.9 * aspect, 0.9 * aspect, m};
    p.qA = random_quat(rng);
    p.qB = random_quat(rng);
    p.xB = Vec3::Zero();
    const Vec3 u = random_unit(rng);
    const double t0 = superquadric_support(p.A, p.qA.toRotationMatrix().transpose() * (-u)) +
                      superquadric_support(p.B, p.qB.toRotationMatrix().transpose() * u);
    p.xA = (t0 - 1e-3) * u;
    for (int pass = 0; pass < 4; ++pass) {
      const ShapeContact c = superquadric_pair_contact(p.A, p.xA, p.qA, p.B, p.xB, p.qB);
      if (c.overlap_m == 0.0)
        p.xA -= 0.01 * u;  // rejected before the search: move in
      else
        p.xA -= (1e-3 - c.overlap_m) * c.normal;
    }
  }
  ContactCounters cold, warm;
  std::vector<ShapeContact> r(ps.size());
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < ps.size(); ++i)
    r[i] = superquadric_pair_contact(ps[i].A, ps[i].xA, ps[i].qA, ps[i].B, ps[i].xB, ps[i].qB, {}, nullptr, &cold);
  const auto t1 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 moved = ps[i].xA + Vec3(1e-5, -2e-5, 1e-5);
    r[i] = superquadric_pair_contact(ps[i].A, moved, ps[i].qA, ps[i].B, ps[i].xB, ps[i].qB, {}, &r[i].warm_start, &warm);
  }
  const auto t2 = std::chrono::steady_clock::now();
  const double ns_cold = std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
  const double ns_warm = std::chrono::duration<double, std::nano>(t2 - t1).count() / n;
  std::printf("m = %g, aspect %g: cold %.0f ns/pair (%.3f it, fallback %.3g, failures %lld), warm %.0f ns/pair "
              "(%.3f it, fallback %.3g, failures %lld); %lld of %lld searched pairs touching\n",
              m, aspect, ns_cold, cold.mean_iterations(), cold.fallback_rate(), static_cast<long long>(cold.failures),
              ns_warm, warm.mean_iterations(), warm.fallback_rate(), static_cast<long long>(warm.failures),
              static_cast<long long>(cold.touching), static_cast<long long>(cold.evaluated));
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 20000;
  const unsigned long long seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 21;
  if (n < 1) {
    std::fprintf(stderr, "wearstep_sq_pair_timing: PAIRS must be a positive integer, got '%s'\n", argv[1]);
    return 2;
  }
  std::mt19937_64 rng(seed);
  time_set(rng, n, 2.0, 1.0);
  time_set(rng, n, 2.0, 0.6);
  time_set(rng, n, 5.0, 0.7);
  time_set(rng, n, 8.0, 0.7);
  // The sphere-sphere overlap and normal, for comparison.
  const int n_sphere = 1000000;
  volatile double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n_sphere; ++i) {
    const Vec3 d(1.9 + 1e-7 * (i % 100), 0.01, 0.0);
    const double dist = d.norm();
    sink = sink + (2.0 - dist) * (d.x() / dist);
  }
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("sphere-sphere overlap and normal: %.1f ns/pair\n",
              std::chrono::duration<double, std::nano>(t1 - t0).count() / n_sphere);
  return 0;
}
