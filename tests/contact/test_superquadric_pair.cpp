// Super-quadric pairs (contact/superquadric_pair.hpp): overlaps, normals and points against
// closed forms and a derivative-free direction search; the polytope fallback; warm starts and
// their frames; continuity while sliding; certified gaps.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "superquadric_fixtures.hpp"

using namespace wearstep;
using namespace wearstep::sq_test;

TEST_CASE("m = 2 spheres reproduce the sphere contact (overlap normal point force)", "[superquadric]") {
  std::mt19937_64 rng(7);
  const ContactParameters law = make_contact_law(1e4, 2.0 / 7.0, 0.9, 0.4, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const double rA = uniform(rng, 0.3, 1.0), rB = uniform(rng, 0.3, 1.0);
    const SuperQuadric A{rA, rA, rA, 2}, B{rB, rB, rB, 2};
    const double delta = (rA + rB) * std::pow(10.0, uniform(rng, -5, -1));
    const Vec3 xB(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    const Vec3 xA = xB + (rA + rB - delta) * random_unit(rng);
    const Quat qA = random_quat(rng), qB = random_quat(rng);
    ContactCounters counters;
    const ShapeContact c = superquadric_pair_contact(A, xA, qA, B, xB, qB, {}, nullptr, &counters);
    const Vec3 d = xA - xB;
    const double dist = d.norm();
    const double ref_overlap = rA + rB - dist;
    const Vec3 ref_n = d / dist;
    REQUIRE(c.touching);
    CHECK(std::abs(c.overlap_m - ref_overlap) <= 1e-9 * ref_overlap);
    CHECK((c.normal - ref_n).norm() <= 1e-9);
    CHECK_FALSE(c.used_fallback);
    // The general path (Newton on the support functions) too: spheres with b = a (1 + 1e-13).
    const SuperQuadric A2{rA, rA * (1 + 1e-13), rA, 2}, B2{rB, rB, rB * (1 + 1e-13), 2};
    const ShapeContact c2 = superquadric_pair_contact(A2, xA, qA, B2, xB, qB);
    REQUIRE(c2.touching);
    // (plus the 1e-13 r by which these shapes differ from the spheres)
    CHECK(std::abs(c2.overlap_m - ref_overlap) <= 1e-9 * ref_overlap + 1e-13 * (rA + rB));
    CHECK((c2.normal - ref_n).norm() <= 1e-9);
    CHECK((c2.point_m - c.point_m).norm() <= 1e-9 * (rA + rB));
    // Contact point: the sphere code's arm from A's centre.
    const Vec3 vA(uniform(rng, -1, 1), 0.3, -0.2), wA(1, 2, 3), vB(0.1, -0.4, 0.5), wB(-2, 0, 1);
    const ContactPoint ca = sphere_contact_point(rA, ref_overlap, ref_n, vA, wA);
    const ContactPoint cb = sphere_contact_point(rB, ref_overlap, Vec3(-ref_n), vB, wB);
    CHECK((c.point_m - (xA + ca.arm)).norm() <= 1e-9 * (rA + rB));
    // Force through the same law.
    auto force = [&](double overlap, const Vec3& n, const Vec3& arm_a, const Vec3& arm_b) {
      ContactInput in;
      in.overlap_m = overlap;
      in.normal = n;
      in.v_rel_m_s = point_velocity(arm_a, vA, wA) - point_velocity(arm_b, vB, wB);
      in.v_drift_m_s = in.v_rel_m_s;
      in.xi_m = Vec3(1e-6, -2e-6, 0.5e-6);
      in.m_eff_kg = 0.01;
      return linear_spring_dashpot(law, in, 1e-5).force_N;
    };
    const Vec3 f_ref = force(ref_overlap, ref_n, ca.arm, cb.arm);
    const Vec3 f_sq = force(c.overlap_m, c.normal, c.point_m - xA, c.point_m - xB);
    // Relative to the spring force: the clipped normal force may be exactly zero.
    CHECK((f_sq - f_ref).norm() <= 1e-9 * std::max(f_ref.norm(), law.k_n_N_per_m * ref_overlap));
    // Walls: plane and cylinder match the sphere formulas too.
    const ShapeContact pl = superquadric_plane_contact(A, Vec3(0, 0, rA - delta), qA, Vec3::Zero(), Vec3::UnitZ());
    CHECK(pl.overlap_m == Approx(delta).epsilon(1e-9));
    CHECK((pl.point_m - Vec3(0, 0, -0.5 * delta)).norm() < 1e-12);
    const double R = 10.0;
    const Vec3 xc = (R - rA + delta) * Vec3(std::cos(trial * 0.1), std::sin(trial * 0.1), 0.0) + Vec3(0, 0, 0.5);
    const ShapeContact cy = superquadric_cylinder_inner_contact(A, xc, qA, R);
    CHECK(cy.overlap_m == Approx(delta).epsilon(1e-9));
    CHECK((cy.normal + Vec3(xc.x(), xc.y(), 0).normalized()).norm() < 1e-9);
  }
  // Separated spheres are not touching.
  const SuperQuadric s{1, 1, 1, 2};
  CHECK_FALSE(superquadric_pair_contact(s, Vec3(2.001, 0, 0), Quat::Identity(), s, Vec3::Zero(), Quat::Identity()).touching);
  CHECK_FALSE(superquadric_pair_contact(s, Vec3(1.5, 1.5, 0), Quat::Identity(), s, Vec3::Zero(), Quat::Identity()).touching);
}

TEST_CASE("aligned blocky particles face to face: exact overlap and normal", "[superquadric]") {
  std::mt19937_64 rng(13);
  const SuperQuadric s{1.0, 0.8, 0.6, 8.0};
  const double half[3] = {s.a_m, s.b_m, s.c_m};
  for (int trial = 0; trial < 20; ++trial) {
    const Quat q = random_quat(rng);
    const Mat3 R = q.toRotationMatrix();
    const Vec3 xB(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    for (int axis = 0; axis < 3; ++axis) {
      const double delta = 1e-3 * std::pow(10.0, uniform(rng, -2, 1));
      const Vec3 xA = xB + R * ((2 * half[axis] - delta) * Vec3::Unit(axis));
      const ShapeContact c = superquadric_pair_contact(s, xA, q, s, xB, q);
      REQUIRE(c.touching);
      CHECK(std::abs(c.overlap_m - delta) <= 1e-8 * s.a_m);
      CHECK((c.normal - R.col(axis)).norm() <= 1e-8);
      CHECK_FALSE(c.failed);
    }
  }
  // Offset faces: the shapes recede towards the face edges, so the depth is below the axial
  // overlap and the normal tilts. Reference: by the mirror symmetry z -> -z the normal lies in
  // the x-y plane; a 1-D golden-section search there.
  for (double offset : {0.2, 0.5, 1.0}) {
    const double axial = 0.01;
    const Vec3 xB = Vec3::Zero(), xA(2 * s.a_m - axial, offset, 0);
    const Mat3 I = Mat3::Identity();
    auto g = [&](double th) { return pair_f(s, xA, I, s, xB, I, Vec3(std::cos(th), std::sin(th), 0)); };
    double lo = -0.3, hi = 0.3;
    const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo), g1 = g(x1), g2 = g(x2);
    for (int it = 0; it < 200; ++it) {
      if (g1 < g2) {
        hi = x2;
        x2 = x1;
        g2 = g1;
        x1 = hi - ratio * (hi - lo);
        g1 = g(x1);
      } else {
        lo = x1;
        x1 = x2;
        g1 = g2;
        x2 = lo + ratio * (hi - lo);
        g2 = g(x2);
      }
    }
    const double th = 0.5 * (lo + hi);
    const double ref = g(th);
    const ShapeContact c = superquadric_pair_contact(s, xA, Quat::Identity(), s, xB, Quat::Identity());
    INFO("offset " << offset << " overlap " << c.overlap_m << " ref " << ref << " axial " << axial << " tilt " << th);
    REQUIRE(c.touching);
    CHECK(std::abs(c.overlap_m - ref) <= 1e-8 * s.a_m);
    CHECK(angle_between(c.normal, Vec3(std::cos(th), std::sin(th), 0)) <= 1e-6);
    if (offset >= 1.0) CHECK(c.overlap_m < axial - 1e-3);  // the axial gap is not the depth
  }
}

namespace {

struct Stats {
  ContactCounters counters;
  int pairs = 0, compared = 0, overlap_bad = 0, normal_bad = 0, verdict_bad = 0, non_finite = 0;
  int reference_missed = 0, uncertified = 0;
  double worst_overlap_rel = 0.0, worst_normal_deg = 0.0;
  double warm_iterations = 0.0;
};

// Tolerances of the comparison with the reference search (reference_pair). That search stops at
// a simplex of 1e-11 rad, where f is flat to second order, so it resolves the overlap to the
// rounding of the support values (about 1e-15 L, L the smallest half-extent) and the normal to
// about sqrt(rounding / curvature), 3e-8 rad (2e-6 degree). What is left is the method's own
// error: Newton stops on its predicted decrease (1e-12 L), which near the middle of a blocky face
// (floored Hessian) underestimates what remains, so the overlap is allowed 1e-9 L and the normal
// normal_tol_deg, small factors above the worst seen at each set of shapes.
constexpr double pair_overlap_tol_L = 1e-9;

Stats run_random_pairs(int n, double m_max, double aspect_min, std::uint64_t seed, double normal_tol_deg) {
  std::mt19937_64 rng(seed);
  Stats st;
  std::vector<Pair> pairs;
  pairs.reserve(n);
  for (int i = 0; i < n; ++i) pairs.push_back(random_pair(rng, m_max, aspect_min));
  std::vector<ShapeContact> results(n);
  for (int i = 0; i < n; ++i) {
    const Pair& p = pairs[i];
    const ShapeContact c = superquadric_pair_contact(p.A, p.xA, p.qA, p.B, p.xB, p.qB, {}, nullptr, &st.counters);
    results[i] = c;
    ++st.pairs;
    if (!std::isfinite(c.overlap_m) || !c.normal.allFinite() || !c.point_m.allFinite()) {
      ++st.non_finite;
      continue;
    }
    const double a_min = min_half_extent(p);
    const double tol = pair_overlap_tol_L * a_min;
    // f at the method's normal is an upper bound of the true minimum: where it lies below the
    // reference, the reference missed the basin (counted, not compared).
    const double f_at_n = pair_f(p.A, p.xA, p.qA.toRotationMatrix(), p.B, p.xB, p.qB.toRotationMatrix(), c.normal);
    const bool certified = std::abs(f_at_n - c.overlap_m) <= 1e-12 * a_min + 1e-12 * std::abs(c.overlap_m);
    if (c.overlap_m != 0.0 && !certified) ++st.uncertified;
    if (c.overlap_m != 0.0 && certified && c.overlap_m < p.ref.f - tol) {
      ++st.reference_missed;
      continue;
    }
    if (std::abs(p.ref.f) > tol && c.touching != (p.ref.f > 0.0)) ++st.verdict_bad;
    if (p.ref.f > 0.0 && c.touching) {
      ++st.compared;
      const double err = std::abs(c.overlap_m - p.ref.f);
      st.worst_overlap_rel = std::max(st.worst_overlap_rel, err / tol);  // 1 = at the allowed limit
      if (err > tol) ++st.overlap_bad;
      const double deg = angle_between(c.normal, p.ref.n) * 180.0 / pi;
      st.worst_normal_deg = std::max(st.worst_normal_deg, deg);
      if (deg > normal_tol_deg) ++st.normal_bad;
    }
  }
  // Warm-started (last result's warm start, particle moved by 1e-4 a): the iterations it takes
  // (timings are in bench/sq_pair_timing.cpp, not here).
  std::int64_t warm_it = 0;
  for (int i = 0; i < n; ++i) {
    const Pair& p = pairs[i];
    const Vec3 moved = p.xA + 1e-4 * p.A.a_m * Vec3(0.6, -0.8, 0.0);
    const ShapeContact c = superquadric_pair_contact(p.A, moved, p.qA, p.B, p.xB, p.qB, {}, &results[i].warm_start);
    warm_it += c.iterations;
  }
  st.warm_iterations = double(warm_it) / n;
  return st;
}

}  // namespace

TEST_CASE("10000 random pairs with m up to 8 and aspect down to 0.5 agree with a direction search", "[superquadric]") {
  const Stats st = run_random_pairs(10000, 8.0, 0.5, 2027, 3e-4);
  INFO("pairs " << st.pairs << " compared " << st.compared << " worst overlap error / allowed "
                << st.worst_overlap_rel << " worst normal " << st.worst_normal_deg << " deg");
  INFO("mean iterations " << st.counters.mean_iterations() << " fallback rate " << st.counters.fallback_rate()
                          << " failure rate " << st.counters.failure_rate() << " worst residual "
                          << st.counters.worst_residual);
  INFO("reference missed the basin " << st.reference_missed << ", uncertified results " << st.uncertified);
  CHECK(st.non_finite == 0);
  CHECK(st.uncertified == 0);
  CHECK(st.reference_missed <= 20);
  CHECK(st.verdict_bad == 0);
  CHECK(st.overlap_bad == 0);
  CHECK(st.normal_bad == 0);
  CHECK(st.counters.failures == 0);
  CHECK(st.compared > 9000);
  WARN("super-quadric pairs m <= 8, aspect >= 0.5: " << st.counters.evaluated << " evaluated, mean iterations "
       << st.counters.mean_iterations() << " (warm-started " << st.warm_iterations << "), fallback rate "
       << st.counters.fallback_rate() << ", failure rate " << st.counters.failure_rate() << ", worst residual "
       << st.counters.worst_residual << "; worst overlap error / allowed " << st.worst_overlap_rel << ", worst normal "
       << st.worst_normal_deg << " deg");
}

TEST_CASE("the fallback alone (expanding polytope) agrees with Newton", "[superquadric]") {
  std::mt19937_64 rng(41);
  ShapeContactOptions epa_only;
  epa_only.max_iterations = 0;  // Newton gives up at once
  epa_only.polish_fallback = false;
  int touching = 0, separated = 0;
  double worst = 0.0, worst_deg = 0.0;
  for (int trial = 0; trial < 400; ++trial) {
    const double m_max = trial < 250 ? 8.0 : 20.0, aspect = trial < 250 ? 0.5 : 0.3;
    auto shape = [&](double a) {
      return SuperQuadric{a, a * uniform(rng, aspect, 1.0), a * uniform(rng, aspect, 1.0), uniform(rng, 2.0, m_max)};
    };
    const SuperQuadric A = shape(1.0), B = shape(uniform(rng, 0.5, 2.0));
    const Quat qA = random_quat(rng), qB = random_quat(rng);
    const Vec3 u = random_unit(rng);
    const double t0 = superquadric_support(A, qA.toRotationMatrix().transpose() * (-u)) +
                      superquadric_support(B, qB.toRotationMatrix().transpose() * u);
    const Vec3 xA = (t0 - uniform(rng, 0.0, 0.15)) * u, xB = Vec3::Zero();
    const ShapeContact ref = superquadric_pair_contact(A, xA, qA, B, xB, qB);
    ContactCounters cc;
    const ShapeContact c = superquadric_pair_contact(A, xA, qA, B, xB, qB, epa_only, nullptr, &cc);
    if (ref.overlap_m == 0.0) continue;  // rejected before either method ran
    REQUIRE(cc.evaluated == 1);
    CHECK_FALSE(c.failed);
    // (Newton still answers when its start already proves separation or is converged.)
    if (!c.used_fallback) continue;
    const double L = std::min({A.a_m, A.b_m, A.c_m, B.a_m, B.b_m, B.c_m});
    if (std::abs(ref.overlap_m) < 1e-9 * L) continue;  // grazing: either verdict is right
    REQUIRE(c.touching == ref.touching);
    if (!c.touching) {
      ++separated;
      continue;
    }
    ++touching;
    // The polytope stops at a support gap of 1e-10 L: the overlap is that close, the normal
    // to about sqrt(gap / curvature).
    worst = std::max(worst, std::abs(c.overlap_m - ref.overlap_m) / L);
    worst_deg = std::max(worst_deg, angle_between(c.normal, ref.normal) * 180 / pi);
    CHECK(std::abs(c.overlap_m - ref.overlap_m) <= 2e-10 * L);
    CHECK(angle_between(c.normal, ref.normal) < 1e-3);
  }
  INFO("touching " << touching << " separated " << separated << " worst overlap difference " << worst
                   << " L, worst normal " << worst_deg << " deg");
  CHECK(touching > 80);
  CHECK(separated > 10);
}

TEST_CASE("beyond the paper's shapes (blockiness up to 20, aspect 0.3): fallback bounded, no silent failure", "[superquadric][stability]") {
  // The stability envelope of the contact detection (docs/superquadric.md): at m <= 20 and
  // aspect >= 0.3 Newton needs the fallback in 1.5% of cold pairs (measured 2026-12-15); bound
  // it at 5%. Every answer is finite, agrees with the reference search (overlap to 1e-9 of the
  // smallest half-extent, normal to 2e-3 degree, same touching verdict) or is marked failed, and
  // failures stay below the default superquadric.max_failure_rate (1e-3), above which a step stops.
  const Stats st = run_random_pairs(2000, 20.0, 0.3, 99, 2e-3);
  CHECK(st.non_finite == 0);
  CHECK(st.uncertified == 0);
  CHECK(st.verdict_bad == 0);
  CHECK(st.overlap_bad == 0);
  CHECK(st.normal_bad == 0);
  CHECK(st.compared > 1800);
  CHECK(st.counters.fallback_rate() <= 0.05);
  CHECK(st.counters.failure_rate() <= 1e-3);
  WARN("super-quadric pairs m <= 20, aspect >= 0.3: " << st.counters.evaluated << " evaluated, mean iterations "
       << st.counters.mean_iterations() << " (warm-started " << st.warm_iterations << "), fallback rate "
       << st.counters.fallback_rate() << ", failure rate " << st.counters.failure_rate() << ", worst residual "
       << st.counters.worst_residual << "; vs reference: " << st.compared << " compared, " << st.overlap_bad
       << " overlap > 1e-9 L, " << st.normal_bad << " normal > 2e-3 deg, " << st.verdict_bad << " touching verdicts differ, "
       << st.reference_missed << " where the reference missed a lower basin");
}

TEST_CASE("touching sphere-like and blocky pairs: no search fails, cold or warm-started", "[superquadric]") {
  // Four shape sets (m = 2 round and elongated, m = 5 and 8 at aspect 0.7) at random
  // orientations, brought to an overlap of about 1e-3 a; searched cold, then warm-started after
  // a small move. A failed search (the fallback too missed its tolerance) counts towards the
  // rate that stops a step. Timing of the same sets: bench/sq_pair_timing.cpp.
  std::mt19937_64 rng(21);
  auto check_set = [&](double m, double aspect) {
    const int n = 3000;
    std::vector<Pair> ps(n);
    for (auto& p : ps) {
      p.A = SuperQuadric{1.0, aspect, aspect, m};
      p.B = SuperQuadric{0.9, 0.9 * aspect, 0.9 * aspect, m};
      p.qA = random_quat(rng);
      p.qB = random_quat(rng);
      p.xB = Vec3::Zero();
      const Vec3 u = random_unit(rng);
      const Mat3 RA = p.qA.toRotationMatrix(), RB = p.qB.toRotationMatrix();
      const double t0 = superquadric_support(p.A, RA.transpose() * (-u)) + superquadric_support(p.B, RB.transpose() * u);
      p.xA = (t0 - 1e-3) * u;
      for (int pass = 0; pass < 4; ++pass) {
        const ShapeContact c = superquadric_pair_contact(p.A, p.xA, p.qA, p.B, p.xB, p.qB);
        if (c.overlap_m == 0.0)
          p.xA -= 0.01 * u;  // rejected early: move in
        else
          p.xA -= (1e-3 - c.overlap_m) * c.normal;
      }
    }
    ContactCounters cc, cw;
    std::vector<ShapeContact> r(n);
    for (int i = 0; i < n; ++i) r[i] = superquadric_pair_contact(ps[i].A, ps[i].xA, ps[i].qA, ps[i].B, ps[i].xB, ps[i].qB, {}, nullptr, &cc);
    for (int i = 0; i < n; ++i) {
      const Vec3 moved = ps[i].xA + Vec3(1e-5, -2e-5, 1e-5);
      r[i] = superquadric_pair_contact(ps[i].A, moved, ps[i].qA, ps[i].B, ps[i].xB, ps[i].qB, {}, &r[i].warm_start, &cw);
    }
    INFO("m = " << m << ", aspect " << aspect << ": cold " << cc.evaluated << " searched, " << cc.touching
                << " touching, " << cc.failures << " failed; warm " << cw.evaluated << " searched, " << cw.failures
                << " failed");
    CHECK(cc.failures == 0);
    CHECK(cw.failures == 0);
    // Most pairs reach the search and touch, so the counts above are over real searches.
    CHECK(cc.evaluated > n / 2);
    CHECK(cc.touching > 0.4 * n);
  };
  check_set(2.0, 1.0);
  check_set(2.0, 0.6);
  check_set(5.0, 0.7);
  check_set(8.0, 0.7);
}

TEST_CASE("extrapolated warm starts: a pair turning steadily is found at the start, at the same minimum",
          "[superquadric]") {
  // Pairs in contact, A turning about a random axis and sliding, a small step at a time (as in
  // a DEM time step: 2e-4 rad and 1e-5 of a half-extent); B still. Each step is searched three
  // ways at the cases' tolerance: from the last warm start (plain), from the last warm start
  // moved on by its last change (extrapolated_warm_start), and, as the reference, to a far
  // tighter tolerance. The extrapolated start must need far fewer Newton iterations and be as
  // accurate: within the tolerance of the reference (a start that is accepted at once is as
  // far off as the decrement test allows, where the plain start's Newton step lands below it).
  std::mt19937_64 rng(77);
  ShapeContactOptions run, tight;
  run.tolerance = 1e-12;  // the cases' superquadric.tolerance
  tight.tolerance = 1e-15;
  tight.max_iterations = 100;
  for (const double m : {3.0, 4.5}) {
    long plain_iterations = 0, extrapolated_iterations = 0, searches = 0, at_start = 0;
    double worst[2] = {0.0, 0.0}, worst_normal[2] = {0.0, 0.0};  // [plain, extrapolated], overlap / L
    long off[2] = {0, 0};                                         // overlap off the reference by > 1e-9 L
    for (int pair = 0; pair < 60; ++pair) {
      const SuperQuadric A{1.0, uniform(rng, 0.7, 1.0), uniform(rng, 0.6, 1.0), m};
      const SuperQuadric B{0.9, uniform(rng, 0.6, 0.9), uniform(rng, 0.6, 0.9), m};
      Quat qA = random_quat(rng);
      const Quat qB = random_quat(rng);
      const Vec3 u = random_unit(rng);
      Vec3 xA = (superquadric_support(A, qA.toRotationMatrix().transpose() * (-u)) +
                 superquadric_support(B, qB.toRotationMatrix().transpose() * u)) *
                u;
      // Move in along u until they touch, then to an overlap of 2e-2 along the contact normal
      // (touching all the way: the turn and slide change it by less).
      for (int pass = 0; pass < 200; ++pass) {
        const ShapeContact c = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB, tight);
        if (!c.touching) {
          xA -= 0.01 * u;
          continue;
        }
        if (std::abs(c.overlap_m - 2e-2) < 1e-4) break;
        xA -= (2e-2 - c.overlap_m) * c.normal;
      }
      const Quat turn(Eigen::AngleAxisd(2e-4, random_unit(rng)));
      const Vec3 slide = 1e-5 * u.cross(random_unit(rng)).normalized();
      WarmStart warm_plain, warm;
      Vec3 step = Vec3::Zero();
      for (int k = 0; k < 30; ++k) {
        qA = (turn * qA).normalized();
        xA += slide;
        const ShapeContact cp = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB, run,
                                                          warm_plain.empty() ? nullptr : &warm_plain);
        const WarmStart start = extrapolated_warm_start(warm, step);
        const ShapeContact ce = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB, run,
                                                          warm.empty() ? nullptr : &start);
        const ShapeContact ct = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB, tight, &ce.warm_start);
        REQUIRE(cp.touching);
        REQUIRE(ce.touching);
        REQUIRE(ct.touching);
        step = warm_start_step(warm, ce.warm_start);
        warm = ce.warm_start;
        warm_plain = cp.warm_start;
        if (k < 2) continue;  // the extrapolation needs two searches behind it
        ++searches;
        plain_iterations += cp.iterations;
        extrapolated_iterations += ce.iterations;
        at_start += ce.iterations == 0 ? 1 : 0;
        const double L = 0.6;  // below every half-extent
        const ShapeContact* c[2] = {&cp, &ce};
        for (int v = 0; v < 2; ++v) {
          const double e = std::abs(c[v]->overlap_m - ct.overlap_m) / L;
          worst[v] = std::max(worst[v], e);
          worst_normal[v] = std::max(worst_normal[v], (c[v]->normal - ct.normal).norm());
          off[v] += e > 1e-9 ? 1 : 0;
        }
      }
    }
    INFO("m = " << m << ": " << searches << " searches; Newton iterations from the last warm start "
                << plain_iterations << ", extrapolated " << extrapolated_iterations << " (" << at_start
                << " stopped at the start); off the reference by over 1e-9 L: plain " << off[0] << ", extrapolated "
                << off[1] << "; worst overlap difference plain " << worst[0] << " L, extrapolated " << worst[1]
                << " L; worst normal difference plain " << worst_normal[0] << ", extrapolated " << worst_normal[1]);
    CHECK(plain_iterations >= searches);  // the plain start needs a Newton step every time
    CHECK(2 * extrapolated_iterations <= plain_iterations);
    CHECK(at_start >= 0.5 * static_cast<double>(searches));
    CHECK(off[1] <= off[0]);
    // The tolerance bounds the predicted error; the plain start's full Newton step lands below it.
    CHECK(worst[1] <= 2.0 * run.tolerance);
    CHECK(worst_normal[1] <= 1e-5);
  }
}

TEST_CASE("warm_start_step and same_warm_start_frame: zero across frames and without a warm start", "[superquadric]") {
  const Vec3 a(0.6, 0.8, 0.0), a2(0.6, 0.79, 0.01);
  const WarmStart in_a{a, WarmStartFrame::body_a}, in_a2{a2, WarmStartFrame::body_a};
  const WarmStart in_b{a, WarmStartFrame::body_b}, in_b2{a2, WarmStartFrame::body_b};
  CHECK((warm_start_step(in_a, in_a2) - (a2 - a)).norm() == 0.0);
  CHECK((warm_start_step(in_b, in_b2) - (a2 - a)).norm() == 0.0);
  CHECK(warm_start_step(WarmStart{}, in_a2) == Vec3::Zero());
  CHECK(warm_start_step(in_a, WarmStart{}) == Vec3::Zero());
  CHECK(warm_start_step(in_a, in_b2) == Vec3::Zero());  // A's frame, then B's
  CHECK(warm_start_step(in_b, in_a2) == Vec3::Zero());
  const WarmStart next = extrapolated_warm_start(in_b2, warm_start_step(in_b, in_b2));
  CHECK(next.normal == a2 + (a2 - a));
  CHECK(next.frame == WarmStartFrame::body_b);
  CHECK(same_warm_start_frame(in_a, in_a2));
  CHECK(same_warm_start_frame(in_b, in_b2));
  CHECK(!same_warm_start_frame(in_a, in_b2));
  CHECK(!same_warm_start_frame(WarmStart{}, in_a2));
  CHECK(WarmStart{}.empty());
  CHECK(!in_b.empty());
}

TEST_CASE("a pair's warm start is kept in the flatter body's frame, unit length", "[superquadric]") {
  // A rounded particle resting on the middle of a blocky one's flat face: the normal follows the
  // face, so it is kept in the blocky body's frame, whichever of the two is A.
  const SuperQuadric blocky{2.0, 1.5, 0.6, 8.0}, round{0.5, 0.5, 0.5, 2.0};
  const Quat q_blocky(Eigen::AngleAxisd(0.3, Vec3(0.2, -0.4, 1.0).normalized()));
  const Quat q_round(Eigen::AngleAxisd(1.1, Vec3(1.0, 0.5, 0.0).normalized()));
  const Vec3 up = q_blocky * Vec3::UnitZ();
  const Vec3 x_round = 1.09 * up;  // 0.01 into the face
  const ShapeContact on_b = superquadric_pair_contact(round, x_round, q_round, blocky, Vec3::Zero(), q_blocky);
  const ShapeContact on_a = superquadric_pair_contact(blocky, Vec3::Zero(), q_blocky, round, x_round, q_round);
  REQUIRE(on_b.touching);
  REQUIRE(on_a.touching);
  CHECK(on_b.warm_start.frame == WarmStartFrame::body_b);
  CHECK(on_a.warm_start.frame == WarmStartFrame::body_a);
  // In the blocky body's frame the normal is its face normal (+z from B to A in the first
  // call, -z in the second), unit length.
  CHECK((on_b.warm_start.normal - Vec3::UnitZ()).norm() < 1e-9);
  CHECK((on_a.warm_start.normal + Vec3::UnitZ()).norm() < 1e-9);
  CHECK(std::abs(on_b.warm_start.normal.norm() - 1.0) < 1e-14);
  // Searched again from the warm start in its frame, the same contact at once.
  const ShapeContact again = superquadric_pair_contact(round, x_round, q_round, blocky, Vec3::Zero(), q_blocky, {},
                                                       &on_b.warm_start);
  CHECK(std::abs(again.overlap_m - on_b.overlap_m) < 1e-12);
  CHECK(again.iterations <= 1);
}

TEST_CASE("sliding in tiny steps gives continuous overlap and normal", "[superquadric]") {
  // A blocky, tilted particle slides across another's top face and down over its rounded end.
  const SuperQuadric B{2.0, 1.5, 0.6, 6.0}, A{0.9, 0.7, 0.5, 5.0};
  const Quat qB = Quat(Eigen::AngleAxisd(0.1, Vec3(0.3, 0.2, 1).normalized()));
  const Quat qA = Quat(Eigen::AngleAxisd(0.35, Vec3(1, 0.5, 0.2).normalized()));
  const double target = 0.005;
  // The path: height nodes every 0.02 in x where the overlap is the target, linear in between.
  const double x0 = -1.5, x1 = 2.7, node = 0.02;
  std::vector<double> zs;
  double z = 1.2;
  for (double x = x0; x <= x1 + node; x += node) {
    for (int it = 0; it < 30; ++it) {
      const ShapeContact c = superquadric_pair_contact(A, Vec3(x, 0.2 * x, z), qA, B, Vec3::Zero(), qB);
      if (!c.touching) {
        z -= 0.01;
        continue;
      }
      const double dz = (c.overlap_m - target) / std::max(0.2, c.normal.z());
      z += dz;
      if (std::abs(dz) < 1e-12) break;
    }
    zs.push_back(z);
  }
  auto path = [&](double x) {
    const double s = (x - x0) / node;
    const int k = std::min(static_cast<int>(zs.size()) - 2, std::max(0, static_cast<int>(std::floor(s))));
    const double t = s - k;
    return Vec3(x, 0.2 * x, (1 - t) * zs[k] + t * zs[k + 1]);
  };
  const double step = 1e-4;
  WarmStart warm;
  ShapeContact prev;
  Vec3 x_prev = Vec3::Zero();
  bool have_prev = false;
  double worst_dd = 0.0, worst_dn = 0.0, min_overlap = 1e300;
  Vec3 n_first = Vec3::Zero();
  int fallbacks = 0, steps = 0;
  const int n_steps = static_cast<int>((x1 - x0) / step);
  for (int k = 0; k <= n_steps; ++k) {
    const Vec3 xA = path(x0 + k * step);
    const ShapeContact c = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB, {}, have_prev ? &warm : nullptr);
    REQUIRE(c.touching);
    min_overlap = std::min(min_overlap, c.overlap_m);
    fallbacks += c.used_fallback ? 1 : 0;
    ++steps;
    if (have_prev) {
      const double moved = (xA - x_prev).norm();
      worst_dd = std::max(worst_dd, std::abs(c.overlap_m - prev.overlap_m) / moved);
      worst_dn = std::max(worst_dn, angle_between(c.normal, prev.normal) / moved);
    } else {
      n_first = c.normal;
    }
    prev = c;
    x_prev = xA;
    warm = c.warm_start;
    have_prev = true;
  }
  const double total_turn = angle_between(n_first, prev.normal);
  INFO("worst |d overlap| / |d x| " << worst_dd << ", worst normal turn rate " << worst_dn << " rad per unit length, "
                                    << fallbacks << " fallbacks in " << steps << " steps, total turn " << total_turn);
  // The depth is 1-Lipschitz in translation (each f(n) is). The normal turns at a rate set by the
  // radii of curvature of the Minkowski difference: bound 50 rad per unit length here (5e-3 rad
  // per step), while a jump between two minima would be 0.1-1 rad in one step.
  CHECK(worst_dd <= 1.0 + 1e-6);
  CHECK(worst_dn <= 50.0);
  CHECK(total_turn > 0.5);  // the path does go round the end
  WARN("sliding: worst |d overlap|/|dx| " << worst_dd << ", worst normal turn " << worst_dn << " rad per unit length ("
       << worst_dn * step << " rad per step), total turn " << total_turn << " rad, min overlap " << min_overlap
       << ", fallbacks " << fallbacks << "/" << steps);
}

TEST_CASE("a certified gap outlasts any motion smaller than it", "[superquadric]") {
  // The engine skips a pair's search while the separation g = -f proven at the last search
  // exceeds the relative displacement plus each body's rotation angle times its bounding radius
  // (engine_superquadric.cpp). Check the bound itself: separated random pairs, then random
  // moves and turns using up to 99% of the gap; a fresh search must still find them apart.
  // Negative control: the same moves and turns scaled to three times the gap must bring some
  // pairs into contact, or the check above could pass with a search that never finds a contact.
  std::mt19937_64 rng(77);
  int checked = 0, touching_at_3x = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    auto shape = [&](double a) {
      return SuperQuadric{a, a * uniform(rng, 0.5, 1.0), a * uniform(rng, 0.5, 1.0), uniform(rng, 2.0, 8.0)};
    };
    const SuperQuadric A = shape(1.0), B = shape(uniform(rng, 0.5, 2.0));
    const Quat qA = random_quat(rng), qB = random_quat(rng);
    const Vec3 u = random_unit(rng);
    const double t0 = superquadric_support(A, qA.toRotationMatrix().transpose() * (-u)) +
                      superquadric_support(B, qB.toRotationMatrix().transpose() * u);
    const Vec3 xA = (t0 + uniform(rng, 0.001, 0.2)) * u;
    const ShapeContact c0 = superquadric_pair_contact(A, xA, qA, B, Vec3::Zero(), qB);
    if (c0.touching || !(c0.overlap_m < 0.0)) continue;  // rejected by the boxes: no gap to certify
    const double gap = -c0.overlap_m;
    // Spend a random share of 99% of the gap on translation and on the two rotations.
    const double budget = 0.99 * gap * uniform(rng, 0.2, 1.0);
    const double s1 = uniform(rng, 0.0, 1.0), s2 = uniform(rng, 0.0, 1.0 - s1);
    const Vec3 move_dir = random_unit(rng), axis_A = random_unit(rng), axis_B = random_unit(rng);
    auto moved_and_turned = [&](double spend) {
      const Vec3 move = s1 * spend * move_dir;
      const double turn_A = s2 * spend / superquadric_bounding_radius_m(A);
      const double turn_B = (1.0 - s1 - s2) * spend / superquadric_bounding_radius_m(B);
      const Quat qA2 = Quat(Eigen::AngleAxisd(turn_A, axis_A)) * qA;
      const Quat qB2 = Quat(Eigen::AngleAxisd(turn_B, axis_B)) * qB;
      return superquadric_pair_contact(A, xA + move, qA2, B, Vec3::Zero(), qB2);
    };
    // (The new search stops at the first direction that proves separation, so its own gap may
    // be smaller than the one left; only the verdict is a property.)
    REQUIRE_FALSE(moved_and_turned(budget).touching);
    touching_at_3x += moved_and_turned(3.0 * gap).touching ? 1 : 0;
    ++checked;
  }
  INFO("pairs checked " << checked << ", touching when moved by three times the gap " << touching_at_3x);
  CHECK(checked > 1000);
  CHECK(touching_at_3x > checked / 40);
}
