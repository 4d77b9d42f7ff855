// Super-quadric shapes and their contact geometry, against closed forms, quadrature and
// brute-force oracles (sampled surfaces, direction searches that share no code with the
// Newton / polytope methods under test).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "wearstep/contact/blade_grid.hpp"
#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"
#include "wearstep/shape/superquadric.hpp"

using namespace wearstep;

namespace {

using Mat3 = Eigen::Matrix3d;

Quat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Quat q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q;
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec3 v(g(rng), g(rng), g(rng));
  return v.normalized();
}

double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Tanh-sinh quadrature on [0, 1]: copes with the (1 - u^m)^(1/m) end-point singularities.
template <class F>
double tanh_sinh(F&& f) {
  const double h = 1.0 / 32.0;
  double sum = 0.0;
  for (int k = -128; k <= 128; ++k) {
    const double t = k * h;
    const double s = 0.5 * pi * std::sinh(t);
    const double e = std::exp(2.0 * s);
    const double one_minus_x = 1.0 / (1.0 + e);  // 1 - x, with x = (1 + tanh s) / 2
    const double x = e / (1.0 + e);
    const double ch = std::cosh(s);
    const double w = 0.25 * pi * std::cosh(t) / (ch * ch);
    if (x <= 0.0 || one_minus_x <= 0.0) continue;
    sum += w * f(x, one_minus_x);
  }
  return h * sum;
}

// Surface point of the standard parametrisation (eta in [-pi/2, pi/2], omega in [-pi, pi]).
Vec3 surface_point(const SuperQuadric& s, double eta, double omega) {
  auto sp = [&](double c) { return (c < 0.0 ? -1.0 : 1.0) * std::pow(std::abs(c), 2.0 / s.m); };
  return {s.a_m * sp(std::cos(eta) * std::cos(omega)), s.b_m * sp(std::cos(eta) * std::sin(omega)),
          s.c_m * sp(std::sin(eta))};
}

// How far the particle (centre x, rotation Rm) reaches past the cylinder of radius R about the z
// axis, by sampling its surface on an N x 2N grid of the parametrisation (negative: inside).
double sampled_cylinder_depth(const SuperQuadric& s, const Vec3& x, const Mat3& Rm, double R, int N) {
  double depth = -1e300;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; j < 2 * N; ++j) {
      const Vec3 p = x + Rm * surface_point(s, -0.5 * pi + pi * i / N, -pi + pi * j / N);
      depth = std::max(depth, std::hypot(p.x(), p.y()) - R);
    }
  return depth;
}

// ---- Independent reference for the penetration depth: a direction search with no derivatives.
// A Fibonacci sphere picks the basin, then Nelder-Mead refines down to a simplex of step_min; a
// second start from the best grid direction away from the first answer guards against a second
// basin.
struct Ref {
  double f = 0.0;
  Vec3 n = Vec3::UnitZ();
};

template <class F>
Ref minimise_over_directions(F&& f, int K, double step_min, int starts = 2) {
  Ref r;
  r.f = std::numeric_limits<double>::infinity();
  const double golden_angle = pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < K; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / K;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Vec3 n(rho * std::cos(k * golden_angle), rho * std::sin(k * golden_angle), z);
    const double v = f(n);
    if (v < r.f) {
      r.f = v;
      r.n = n;
    }
  }
  // Nelder-Mead in the gnomonic chart about the current answer, restarted twice with a
  // smaller simplex (it adapts to the long curved valleys of blocky shapes, where a fixed
  // pattern search crawls).
  auto nelder_mead = [&](Ref r, double size) {
    for (int restart = 0; restart < 3; ++restart, size *= 0.1) {
      const Vec3 n0 = r.n;
      const Vec3 t1 = (std::abs(n0.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n0).normalized();
      const Vec3 t2 = n0.cross(t1);
      auto dir = [&](const Eigen::Vector2d& u) { return Vec3((n0 + u.x() * t1 + u.y() * t2).normalized()); };
      Eigen::Vector2d u[3] = {Eigen::Vector2d::Zero(), Eigen::Vector2d(size, 0), Eigen::Vector2d(0, size)};
      double fu[3] = {r.f, f(dir(u[1])), f(dir(u[2]))};
      for (int it = 0; it < 3000; ++it) {
        int o[3] = {0, 1, 2};
        std::sort(o, o + 3, [&](int p, int q) { return fu[p] < fu[q]; });
        const int ib = o[0], im = o[1], iw = o[2];
        if (std::max((u[im] - u[ib]).norm(), (u[iw] - u[ib]).norm()) < step_min) break;
        const Eigen::Vector2d c = 0.5 * (u[ib] + u[im]);
        const Eigen::Vector2d ur = c + (c - u[iw]);
        const double fr = f(dir(ur));
        if (fr < fu[ib]) {
          const Eigen::Vector2d ue = c + 2.0 * (c - u[iw]);
          const double fe = f(dir(ue));
          if (fe < fr) {
            u[iw] = ue;
            fu[iw] = fe;
          } else {
            u[iw] = ur;
            fu[iw] = fr;
          }
        } else if (fr < fu[im]) {
          u[iw] = ur;
          fu[iw] = fr;
        } else {
          const Eigen::Vector2d uc = fr < fu[iw] ? Eigen::Vector2d(c + 0.5 * (ur - c)) : Eigen::Vector2d(c + 0.5 * (u[iw] - c));
          const double fc = f(dir(uc));
          if (fc < std::min(fr, fu[iw])) {
            u[iw] = uc;
            fu[iw] = fc;
          } else {
            for (int k : {im, iw}) {
              u[k] = u[ib] + 0.5 * (u[k] - u[ib]);
              fu[k] = f(dir(u[k]));
            }
          }
        }
      }
      const int ib = fu[0] <= fu[1] ? (fu[0] <= fu[2] ? 0 : 2) : (fu[1] <= fu[2] ? 1 : 2);
      if (fu[ib] < r.f) r = Ref{fu[ib], dir(u[ib])};
    }
    return r;
  };
  auto local_search = [&](const Ref& r) { return nelder_mead(r, std::sqrt(4.0 * pi / K)); };
  Ref best = local_search(r);
  // Second start: the best grid direction more than 30 degrees from the first answer.
  if (starts > 1) {
    Ref other;
    other.f = std::numeric_limits<double>::infinity();
    for (int k = 0; k < K; ++k) {
      const double z = 1.0 - (2.0 * k + 1.0) / K;
      const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Vec3 n(rho * std::cos(k * golden_angle), rho * std::sin(k * golden_angle), z);
      if (n.dot(best.n) > std::cos(pi / 6)) continue;
      const double v = f(n);
      if (v < other.f) {
        other.f = v;
        other.n = n;
      }
    }
    if (std::isfinite(other.f)) {
      const Ref r2 = local_search(other);
      if (r2.f < best.f) best = r2;
    }
  }
  return best;
}

double pair_f(const SuperQuadric& A, const Vec3& xA, const Mat3& RA, const SuperQuadric& B, const Vec3& xB,
              const Mat3& RB, const Vec3& n) {
  return superquadric_support(A, RA.transpose() * (-n)) + superquadric_support(B, RB.transpose() * n) - n.dot(xA - xB);
}

Ref reference_pair(const SuperQuadric& A, const Vec3& xA, const Quat& qA, const SuperQuadric& B, const Vec3& xB,
                   const Quat& qB, int K = 1500, double step_min = 1e-11, int starts = 2) {
  const Mat3 RA = qA.toRotationMatrix(), RB = qB.toRotationMatrix();
  return minimise_over_directions([&](const Vec3& n) { return pair_f(A, xA, RA, B, xB, RB, n); }, K, step_min,
                                  starts);
}

struct Pair {
  SuperQuadric A, B;
  Vec3 xA, xB;
  Quat qA, qB;
  Ref ref;
};

// Random pair with a small overlap: place A along a random direction where the extents along it
// just touch, then move it in by the target overlap, correcting with the reference twice.
Pair random_pair(std::mt19937_64& rng, double m_max, double aspect_min) {
  Pair p;
  auto shape = [&](double a) {
    return SuperQuadric{a, a * uniform(rng, aspect_min, 1.0), a * uniform(rng, aspect_min, 1.0), uniform(rng, 2.0, m_max)};
  };
  p.A = shape(1.0);
  p.B = shape(uniform(rng, 0.5, 2.0));
  p.qA = random_quat(rng);
  p.qB = random_quat(rng);
  p.xB = Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  const Vec3 u = random_unit(rng);
  const Mat3 RA = p.qA.toRotationMatrix(), RB = p.qB.toRotationMatrix();
  const double t0 = superquadric_support(p.A, RA.transpose() * (-u)) + superquadric_support(p.B, RB.transpose() * u);
  const double a_min = std::min({p.A.a_m, p.A.b_m, p.A.c_m, p.B.a_m, p.B.b_m, p.B.c_m});
  const double target = a_min * std::pow(10.0, uniform(rng, -4.0, -1.7));
  double t = t0;
  for (int k = 0; k < 3; ++k) {
    p.xA = p.xB + t * u;
    const Ref r = reference_pair(p.A, p.xA, p.qA, p.B, p.xB, p.qB, k < 2 ? 400 : 1500, k < 2 ? 1e-6 : 1e-11, k < 2 ? 1 : 2);
    p.ref = r;
    if (k == 2) break;
    t -= (target - r.f) / std::max(0.2, r.n.dot(u));
  }
  return p;
}

double min_half_extent(const Pair& p) { return std::min({p.A.a_m, p.A.b_m, p.A.c_m, p.B.a_m, p.B.b_m, p.B.c_m}); }

}  // namespace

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

TEST_CASE("plane contact of a rotated super-quadric matches surface sampling", "[superquadric]") {
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 12; ++trial) {
    const SuperQuadric s{1.0, uniform(rng, 0.5, 1), uniform(rng, 0.5, 1), uniform(rng, 2, 10)};
    const Quat q = random_quat(rng);
    const Mat3 R = q.toRotationMatrix();
    const Vec3 n = trial == 0 ? Vec3(0, 0, 1) : random_unit(rng);
    const Vec3 x(0.1, -0.2, 0.3);
    const double h = superquadric_support(s, R.transpose() * (-n));
    const Vec3 plane_point = x - (h - 0.01) * n;  // 0.01 deep
    const ShapeContact c = superquadric_plane_contact(s, x, q, plane_point, n);
    CHECK(c.touching);
    CHECK(c.overlap_m == Approx(0.01).epsilon(1e-10));
    CHECK((c.normal - n).norm() < 1e-15);
    double brute = -1e300;
    const int N = 600;
    for (int i = 0; i <= N; ++i)
      for (int j = 0; j < 2 * N; ++j) {
        const Vec3 p = x + R * surface_point(s, -0.5 * pi + pi * i / N, -pi + pi * j / N);
        brute = std::max(brute, n.dot(plane_point - p));
      }
    CHECK(brute <= c.overlap_m + 1e-12);
    CHECK(c.overlap_m - brute <= 1e-4);
    // The contact point is half the depth above the deepest point, which is on the surface.
    const Vec3 deepest = c.point_m - 0.5 * c.overlap_m * n;
    CHECK(std::abs(superquadric_inside_outside(s, R.transpose() * (deepest - x)) - 1.0) < 1e-12);
  }
}

TEST_CASE("cylinder inner wall contact matches surface sampling", "[superquadric]") {
  std::mt19937_64 rng(19);
  const double R = 20.0;
  for (int trial = 0; trial < 12; ++trial) {
    const SuperQuadric s{1.0, uniform(rng, 0.5, 1), uniform(rng, 0.5, 1), trial < 3 ? 8.0 : uniform(rng, 2, 8)};
    // The first three: a flat face against the wall (the two-maxima case).
    const Quat q = trial < 3 ? Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ())) : random_quat(rng);
    const double phi = uniform(rng, -pi, pi);
    const Mat3 Rm = q.toRotationMatrix();
    const Vec3 u(std::cos(phi), std::sin(phi), 0);
    const double h = superquadric_support(s, Rm.transpose() * u);
    const Vec3 x = (R - h + 0.01) * u + Vec3(0, 0, 1);
    const ShapeContact c = superquadric_cylinder_inner_contact(s, x, q, R);
    const double brute = sampled_cylinder_depth(s, x, Rm, R, 600);
    INFO("trial " << trial << " overlap " << c.overlap_m << " brute " << brute);
    CHECK(c.touching);
    CHECK(c.overlap_m >= brute - 1e-12);   // a real point of the particle, at least as deep as any sample
    CHECK(c.overlap_m - brute <= 1e-4);
    CHECK(std::abs(c.normal.z()) < 1e-15);
    // Not touching when moved away from the wall.
    CHECK_FALSE(superquadric_cylinder_inner_contact(s, x - (c.overlap_m + 1e-3) * u, q, R).touching);
  }
}

// Minimum of f over [lo, hi] by a dense scan, then golden-section search between the best
// sample's neighbours: no derivatives and nothing shared with the contact code's searches.
template <class F>
double dense_scan_minimum(F&& f, double lo, double hi, int n) {
  double best = std::numeric_limits<double>::infinity(), xb = lo;
  const double st = (hi - lo) / n;
  for (int k = 0; k <= n; ++k) {
    const double v = f(lo + k * st);
    if (v < best) {
      best = v;
      xb = lo + k * st;
    }
  }
  double a = std::max(lo, xb - st), b = std::min(hi, xb + st);
  for (int it = 0; it < 120; ++it) {
    const double m1 = a + 0.381966 * (b - a), m2 = a + 0.618034 * (b - a);
    if (f(m1) < f(m2))
      b = m2;
    else
      a = m1;
  }
  return std::min(best, f(0.5 * (a + b)));
}

TEST_CASE("cylinder depth equals the particle's largest radius from a dense azimuth scan", "[superquadric]") {
  // Bowl and particles in the proportions of case 3 (radius 67.5 against half-extents of
  // 0.3-0.8): the depth is max over phi of u(phi) . x + h(R^T u(phi)), less the radius.
  std::mt19937_64 rng(37);
  const double R = 67.5;
  double short_by = 0.0, deeper_by = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    const SuperQuadric s{uniform(rng, 0.5, 0.8), uniform(rng, 0.3, 0.8), uniform(rng, 0.3, 0.8), uniform(rng, 2.5, 6)};
    const Quat q = random_quat(rng);
    const Mat3 Rm = q.toRotationMatrix();
    const double phi = uniform(rng, -pi, pi);
    const Vec3 u(std::cos(phi), std::sin(phi), 0);
    const Vec3 x = (R - superquadric_support(s, Rm.transpose() * u) + uniform(rng, 0.0, 0.05)) * u + Vec3(0, 0, 1);
    const ShapeContact c = superquadric_cylinder_inner_contact(s, x, q, R);
    const double rho = std::hypot(x.x(), x.y()), half = std::asin(superquadric_bounding_radius_m(s) / rho);
    const double phi_x = std::atan2(x.y(), x.x());
    const double ref = -dense_scan_minimum(
                           [&](double p) {
                             const Vec3 w(std::cos(p), std::sin(p), 0);
                             return -(w.dot(x) + superquadric_support(s, Rm.transpose() * w));
                           },
                           phi_x - half, phi_x + half, 4000) -
                       R;
    short_by = std::max(short_by, ref - c.overlap_m);
    deeper_by = std::max(deeper_by, c.overlap_m - ref);
  }
  // Both within rounding of the radius (1e-16 * 67.5 = 7e-15): the search finds the maximum, and
  // its depth is a real point's (at most what the scan's maximum allows).
  CHECK(short_by < 1e-13);
  CHECK(deeper_by < 2e-13);
}

TEST_CASE("triangle edge contacts sit at the root of the edge function's derivative", "[superquadric]") {
  // Where the contact is with an edge, its normal n(theta) = cos theta N + sin theta u minimises
  // f(theta) = n . (p0 - s(theta)) (s the particle's support point in -n): f'(theta) = 0. The
  // reference root is found by bisection on f' (exact to rounding, where a search on f alone
  // can only place theta to about the square root of rounding: f is that flat at its minimum).
  std::mt19937_64 rng(41);
  const Vec3 va(-0.5, -0.3, 0), vb(0.6, -0.2, 0), vc(0.0, 0.7, 0);
  int edges = 0, beyond_1e9 = 0;
  double worst_angle = 0.0, worst_f = 0.0;
  for (int trial = 0; trial < 3000; ++trial) {
    const SuperQuadric s{uniform(rng, 0.5, 0.8), uniform(rng, 0.3, 0.8), uniform(rng, 0.3, 0.8), uniform(rng, 2.5, 6)};
    const Quat q = random_quat(rng);
    const Vec3 x(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), uniform(rng, 0.0, 0.8));
    TriangleFeature feature;
    const ShapeContact c = superquadric_triangle_contact(s, x, q, va, vb, vc, ShapeContactOptions{}, &feature);
    const int k = static_cast<int>(feature) - static_cast<int>(TriangleFeature::edge_ab);
    if (!c.touching || k < 0 || k > 2) continue;
    const Vec3 v[3] = {va - x, vb - x, vc - x};
    const Vec3 p0 = v[k], e = v[(k + 1) % 3] - p0;
    const Vec3 N = (v[1] - v[0]).cross(v[2] - v[0]).normalized();
    Vec3 u = e.cross(N).normalized();
    if (u.dot(v[(k + 2) % 3] - p0) > 0.0) u = -u;
    const Mat3 Rm = q.toRotationMatrix();
    auto f_at = [&](double th, double& f1) {
      const Vec3 n = std::cos(th) * N + std::sin(th) * u, dn = std::cos(th) * u - std::sin(th) * N;
      Vec3 sl;
      superquadric_support_point(s, Rm.transpose() * (-n), sl);
      f1 = dn.dot(p0 - Rm * sl);
      return n.dot(p0 - Rm * sl);
    };
    const double th = std::atan2(c.normal.dot(u), c.normal.dot(N));
    double lo = th - 1e-4, hi = th + 1e-4, f1lo, f1hi;
    f_at(lo, f1lo);
    f_at(hi, f1hi);
    REQUIRE(f1lo < 0.0);
    REQUIRE(f1hi > 0.0);
    for (int it = 0; it < 100; ++it) {
      double f1m;
      f_at(0.5 * (lo + hi), f1m);
      (f1m < 0.0 ? lo : hi) = 0.5 * (lo + hi);
    }
    double f1;
    const double f_ref = f_at(0.5 * (lo + hi), f1);
    const double angle = std::abs(0.5 * (lo + hi) - th);
    ++edges;
    beyond_1e9 += angle > 1e-9 ? 1 : 0;
    worst_angle = std::max(worst_angle, angle);
    worst_f = std::max(worst_f, std::abs(c.overlap_m - f_ref));
  }
  INFO("edge contacts " << edges << ", normals beyond 1e-9 rad " << beyond_1e9 << ", worst " << worst_angle);
  CHECK(edges > 1000);
  // A search on f alone (Brent, before 2026-12-18) left half of them beyond 1e-9 rad, the worst
  // at 8e-8; Newton on f' places nearly all to 1e-9 (the rest where Brent takes over).
  CHECK(beyond_1e9 < edges / 10);
  CHECK(worst_angle < 1e-7);
  CHECK(worst_f < 1e-13);
}

TEST_CASE("cylinder bound: never rules out a particle that touches the wall, rules out those clearly inside", "[superquadric]") {
  // Against the full search: over random shapes, orientations and distances from the wall, a
  // particle ruled out must not touch (and its surface samples must stay inside), and a particle
  // whose full search finds it further than its bound's slack r^2 / rho inside must be ruled out.
  std::mt19937_64 rng(29);
  const double R = 20.0;
  int ruled_out = 0, touching = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const SuperQuadric s{1.0, uniform(rng, 0.5, 1), uniform(rng, 0.5, 1), uniform(rng, 2, 8)};
    const double r_bound = superquadric_bounding_radius_m(s);
    const Quat q = random_quat(rng);
    const Mat3 Rm = q.normalized().toRotationMatrix();
    const double phi = uniform(rng, -pi, pi);
    const Vec3 u(std::cos(phi), std::sin(phi), 0);
    const double h = superquadric_support(s, Rm.transpose() * u);
    const Vec3 x = (R - h + uniform(rng, -0.3, 0.05)) * u + Vec3(0, 0, 1);
    const ShapeContact c = superquadric_cylinder_inner_contact(s, x, q, R);
    const bool may = superquadric_cylinder_may_touch(s, x, Rm, r_bound, R);
    touching += c.touching ? 1 : 0;
    if (!may) {
      ++ruled_out;
      INFO("trial " << trial << " overlap " << c.overlap_m);
      CHECK_FALSE(c.touching);
      CHECK(sampled_cylinder_depth(s, x, Rm, R, 60) < 0.0);
    } else {
      // Ruled in: then the particle comes within the bound's slack of the wall.
      const double rho = std::hypot(x.x(), x.y());
      CHECK(c.overlap_m > -(r_bound * r_bound / rho) * 1.01 - 1e-12);
    }
  }
  // Both outcomes occur (the trials span touching and clearly inside).
  CHECK(ruled_out > 100);
  CHECK(touching > 30);
}

TEST_CASE("triangle contact of spheres matches the exact closest point and blocky faces are closed form", "[superquadric]") {
  std::mt19937_64 rng(23);
  const Vec3 a(0, 0, 0), b(2, 0, 0), c(0.3, 1.5, 0.2);
  const Vec3 N = (b - a).cross(c - a).normalized();
  int counts[3] = {0, 0, 0};
  for (int trial = 0; trial < 3000; ++trial) {
    const double r = uniform(rng, 0.2, 0.6);
    const SuperQuadric s{r, r, r, 2};
    const Vec3 target = a + uniform(rng, -0.3, 1.2) * (b - a) + uniform(rng, -0.3, 1.2) * (c - a);
    const ClosestPoint cp0 = closest_point_on_triangle(target, a, b, c);
    const Vec3 dir = random_unit(rng);
    const Vec3 centre = cp0.point + (r * uniform(rng, 0.5, 0.999)) * (dir.dot(N) < 0 ? Vec3(-dir) : dir);
    if (N.dot(centre - a) <= 0.0) continue;
    const ClosestPoint cp = closest_point_on_triangle(centre, a, b, c);
    const double dist = std::sqrt(cp.distance2);
    TriangleFeature feature;
    const ShapeContact sc = superquadric_triangle_contact(s, centre, random_quat(rng), a, b, c, {}, &feature);
    if (dist >= r) {
      CHECK_FALSE(sc.touching);
      continue;
    }
    REQUIRE(sc.touching);
    CHECK(std::abs(sc.overlap_m - (r - dist)) <= 1e-9 * r);
    CHECK((sc.normal - (centre - cp.point) / dist).norm() <= 1e-7);
    const int kind = cp.feature == TriangleFeature::face ? 0 : (int(cp.feature) <= int(TriangleFeature::edge_ca) ? 1 : 2);
    ++counts[kind];
    if (dist > 1e-6) CHECK(feature == cp.feature);
  }
  CHECK(counts[0] > 100);
  CHECK(counts[1] > 100);
  CHECK(counts[2] > 30);
  // A blocky particle lying on the face: the support point in -N, closed form.
  const SuperQuadric s{0.3, 0.25, 0.1, 8};
  const Quat q = Quat::FromTwoVectors(Vec3::UnitZ(), N);
  const Vec3 centre = a + 0.5 * (b - a) + 0.3 * (c - a) + (0.1 - 0.002) * N;
  TriangleFeature feature;
  const ShapeContact sc = superquadric_triangle_contact(s, centre, q, a, b, c, {}, &feature);
  REQUIRE(sc.touching);
  CHECK(feature == TriangleFeature::face);
  CHECK(sc.overlap_m == Approx(0.002).epsilon(1e-9));
  CHECK((sc.normal - N).norm() < 1e-14);
}

TEST_CASE("triangle contact of blocky particles agrees with a direction search", "[superquadric]") {
  std::mt19937_64 rng(29);
  const Vec3 a(0, 0, 0), b(1.5, 0, 0), c(0.2, 1.2, 0);
  int compared = 0, bad = 0, separated = 0, missed = 0;
  double worst = 0.0, worst_deg = 0.0;
  for (int trial = 0; trial < 120; ++trial) {
    const SuperQuadric s{0.4, 0.4 * uniform(rng, 0.5, 1), 0.4 * uniform(rng, 0.5, 1), uniform(rng, 2, 8)};
    const Quat q = random_quat(rng);
    const Mat3 R = q.toRotationMatrix();
    const Vec3 target = a + uniform(rng, -0.2, 1.1) * (b - a) + uniform(rng, -0.2, 1.1) * (c - a);
    const ClosestPoint cp = closest_point_on_triangle(target, a, b, c);
    Vec3 u = random_unit(rng);
    if (u.z() < 0) u.z() = -u.z();
    // Reference f over directions with the triangle's support max(n . v).
    auto f_at = [&](const Vec3& x, const Vec3& n) {
      return superquadric_support(s, R.transpose() * (-n)) - n.dot(x) + std::max({n.dot(a), n.dot(b), n.dot(c)});
    };
    // Overlap 0.01 of the extents along u (so the depth is at most that: small overlaps).
    const double along = superquadric_support(s, R.transpose() * (-u)) + std::max({u.dot(a), u.dot(b), u.dot(c)}) -
                         u.dot(cp.point) - 0.01;
    Vec3 x = cp.point + along * u;
    // Two coarse passes move it along the (coarse) normal to a small target overlap.
    const double depth_target = 0.01 * std::pow(10.0, uniform(rng, -1.5, 0.0));
    for (int pass = 0; pass < 2; ++pass) {
      const Ref coarse = minimise_over_directions([&](const Vec3& n) { return f_at(x, n); }, 3000, 1e-7, 1);
      x -= (depth_target - coarse.f) * coarse.n;
    }
    if (Vec3(0, 0, 1).dot(x) <= 0.0) continue;
    // The triangle's support max(n . v) has ridges where pattern searches can stop short. f at any
    // n is an upper bound of the depth, so the method (its f certified) must come out no higher
    // than the reference; where it is lower the reference stopped short (counted).
    Ref ref = minimise_over_directions([&](const Vec3& n) { return f_at(x, n); }, 3000, 1e-11, 2);
    // Plus the smooth pieces of f, each minimised on its own and scored by the true f: the face
    // normal, each vertex's g(n) = h(-n) - n.x + n.v (no ridge), and
    // each edge's great circle across it (a dense scan, then golden section).
    auto consider = [&](const Vec3& n) {
      const double v = f_at(x, n);
      if (v < ref.f) ref = Ref{v, n};
    };
    consider((b - a).cross(c - a).normalized());
    for (const Vec3& v : {a, b, c}) {
      const Ref rv = minimise_over_directions(
          [&](const Vec3& n) { return superquadric_support(s, R.transpose() * (-n)) - n.dot(x) + n.dot(v); }, 2000,
          1e-11, 1);
      consider(rv.n);
    }
    const Vec3 tri[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = (tri[(k + 1) % 3] - tri[k]).normalized();
      const Vec3 w1 = (std::abs(e.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(e).normalized(), w2 = e.cross(w1);
      auto g = [&](double th) { return f_at(x, std::cos(th) * w1 + std::sin(th) * w2); };
      double best_th = 0.0, best_g = 1e300;
      for (int j = 0; j < 20000; ++j) {
        const double th = 2 * pi * j / 20000;
        if (g(th) < best_g) {
          best_g = g(th);
          best_th = th;
        }
      }
      double lo = best_th - 2 * pi / 20000, hi = best_th + 2 * pi / 20000;
      for (int it = 0; it < 60; ++it) {
        const double m1 = lo + 0.382 * (hi - lo), m2 = lo + 0.618 * (hi - lo);
        (g(m1) < g(m2) ? hi : lo) = g(m1) < g(m2) ? m2 : m1;
      }
      consider(std::cos(0.5 * (lo + hi)) * w1 + std::sin(0.5 * (lo + hi)) * w2);
    }
    const ShapeContact sc = superquadric_triangle_contact(s, x, q, a, b, c);
    if (!sc.touching && sc.overlap_m < 0.0) {
      // Separation claimed: f at the returned normal must certify it.
      CHECK(f_at(x, sc.normal) == Approx(sc.overlap_m).margin(1e-12));
      CHECK(ref.f <= 1e-12);
      ++separated;
      continue;
    }
    if (ref.f <= 1e-4 * 0.2 || ref.n.z() < 0.0) continue;  // back-side minima are not front contacts
    ++compared;
    INFO("trial " << trial << " m " << s.m << " ref " << ref.f << " n_ref " << ref.n.transpose() << " got " << sc.overlap_m
                  << " n " << sc.normal.transpose());
    REQUIRE(sc.touching);
    const double err = std::abs(sc.overlap_m - ref.f);
    const double deg = angle_between(sc.normal, ref.n) * 180 / pi;
    // The reference resolves the overlap to rounding (about 1e-15 c) and the normal to about
    // 2e-6 degree (see pair_overlap_tol_L); the method is allowed small factors above the worst
    // it leaves: 2e-12 c and 3e-4 degree.
    const double tol = 2e-12 * s.c_m;
    CHECK(std::abs(f_at(x, sc.normal) - sc.overlap_m) < 1e-12);  // certified
    if (sc.overlap_m < ref.f - 1e-3 * ref.f) {
      ++missed;  // lower than the reference: the reference stopped short
      continue;
    }
    worst = std::max(worst, err / ref.f);
    worst_deg = std::max(worst_deg, deg);
    if (sc.overlap_m > ref.f + tol || deg > 3e-4) {
      ++bad;
      TriangleFeature feat;
      superquadric_triangle_contact(s, x, q, a, b, c, {}, &feat);
      WARN("bad: feature " << int(feat) << " got " << sc.overlap_m << " (f there " << f_at(x, sc.normal) << ") n "
           << sc.normal.transpose() << " ref " << ref.f << " n " << ref.n.transpose());
    }
  }
  INFO("compared " << compared << " separated " << separated << " reference missed " << missed
                    << " worst overlap error " << worst << " worst normal " << worst_deg << " deg");
  CHECK(missed <= 2);
  CHECK(compared > 60);
  CHECK(bad == 0);
}

namespace {

TriangleMesh small_blade() { return build_blade_mesh(0.02, 0.004, 0.007, 0.0001, 0.0008); }

}  // namespace

TEST_CASE("mesh contacts of m = 2 spheres equal BladeGrid::find", "[superquadric]") {
  const TriangleMesh mesh = small_blade();
  const double r = 0.0006;
  const BladeGrid smc(mesh.V_m, mesh.F, r);
  const MeshAdjacency adj = build_mesh_adjacency(mesh.V_m, mesh.F);
  const SuperQuadric s{r, r, r, 2};
  std::mt19937_64 rng(31);
  int contacts = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    // Centres near the surface: faces, edges and corners.
    Vec3 x(uniform(rng, -0.0105, 0.0105), uniform(rng, -0.0025, 0.0025), uniform(rng, -0.0004, 0.0076));
    if (trial % 3 == 0) x.x() = (trial % 2 ? 1 : -1) * uniform(rng, 0.0098, 0.0104);
    MeshContact ref[16];
    const int n_ref = smc.find(x, r, ref, 16);
    SuperquadricMeshContact got[16];
    const int n_got = superquadric_mesh_contacts(s, x, Quat::Identity(), mesh.V_m, mesh.F, adj, nullptr, 0, got, 16);
    // BladeGrid::find is unsigned; compare only where the centre is outside the blade.
    const bool outside = x.x() > 0.01 || x.x() < -0.01 || x.y() > 0.002 || x.y() < -0.002 || x.z() < 0.0001 || x.z() > 0.0071;
    if (!outside) continue;
    INFO("centre " << x.transpose() * 1e3 << " mm");
    REQUIRE(n_got == n_ref);
    for (int k = 0; k < n_ref; ++k) {
      CHECK(got[k].triangle == ref[k].triangle);
      CHECK(std::abs(got[k].contact.overlap_m - ref[k].overlap_m) <= 1e-9 * r);
      CHECK((got[k].contact.normal - ref[k].normal).norm() <= 1e-6);
    }
    contacts += n_ref;
  }
  CHECK(contacts > 300);
}

TEST_CASE("mesh contacts of blocky particles are one per flat face or edge or corner", "[superquadric]") {
  const TriangleMesh mesh = small_blade();
  const MeshAdjacency adj = build_mesh_adjacency(mesh.V_m, mesh.F);
  const SuperQuadric s{0.0015, 0.001, 0.0005, 6};
  const double top = 0.0071;
  SuperquadricMeshContact out[16];
  std::mt19937_64 rng(37);
  for (int trial = 0; trial < 50; ++trial) {
    // Lying flat on the top face (spanning several triangles), slightly turned about z.
    const Quat q(Eigen::AngleAxisd(uniform(rng, -pi, pi), Vec3::UnitZ()));
    const Vec3 x(uniform(rng, -0.006, 0.006), uniform(rng, -0.0003, 0.0003), top + s.c_m - 2e-5);
    const int n = superquadric_mesh_contacts(s, x, q, mesh.V_m, mesh.F, adj, nullptr, 0, out, 16);
    REQUIRE(n == 1);
    CHECK(out[0].feature == TriangleFeature::face);
    CHECK(out[0].contact.overlap_m == Approx(2e-5).epsilon(1e-8));
    CHECK((out[0].contact.normal - Vec3::UnitZ()).norm() < 1e-12);
  }
  for (int trial = 0; trial < 50; ++trial) {
    // Tilted 45 degrees about x and pressed onto the long top edge at y = +2 mm.
    const Quat q(Eigen::AngleAxisd(pi / 4 + uniform(rng, -0.2, 0.2), Vec3::UnitX()));
    const Mat3 R = q.toRotationMatrix();
    const Vec3 edge_point(uniform(rng, -0.006, 0.006), 0.002, top);
    // Depth against the edge line by a fine scan of normals across it; place the particle 1e-5 deep.
    Vec3 x = edge_point + 0.0011 * Vec3(0, 1, 1).normalized();
    Vec3 n_min = Vec3::Zero();
    for (int pass = 0; pass < 3; ++pass) {
      double g_min = 1e300;
      for (int k = 0; k <= 20000; ++k) {
        const double th = 0.5 * pi * k / 20000;
        const Vec3 n(0, std::cos(th), std::sin(th));
        const double g = superquadric_support(s, R.transpose() * (-n)) + n.dot(edge_point - x);
        if (g < g_min) {
          g_min = g;
          n_min = n;
        }
      }
      x += (g_min - 1e-5) * n_min;
    }
    const int n = superquadric_mesh_contacts(s, x, q, mesh.V_m, mesh.F, adj, nullptr, 0, out, 16);
    INFO("trial " << trial);
    REQUIRE(n == 1);
    const int f = int(out[0].feature);
    CHECK(f >= int(TriangleFeature::edge_ab));
    CHECK(f <= int(TriangleFeature::edge_ca));
    // The scan's minimum is an upper bound of the depth, within its resolution (the depth is flat
    // to |theta|^(m/(m-1)) at a face, so 8e-5 rad steps leave up to ~1e-9 m).
    CHECK(out[0].contact.overlap_m <= 1e-5 * (1 + 1e-9));
    CHECK(out[0].contact.overlap_m >= 1e-5 * (1 - 1e-3));
    CHECK(angle_between(out[0].contact.normal, n_min) < 2e-3);
    CHECK(std::abs(out[0].contact.normal.x()) < 1e-6);
  }
  for (int trial = 0; trial < 30; ++trial) {
    // A surface point whose outward normal nu has -nu inside the corner's normal cone, placed so
    // that the corner (10, 2, 7.1) mm lies 1e-5 inside it along nu: the vertex's depth is 1e-5.
    const Vec3 corner(0.01, 0.002, top);
    const Vec3 nu = -Vec3(uniform(rng, 0.3, 1), uniform(rng, 0.3, 1), uniform(rng, 0.3, 1)).normalized();
    const Quat q = random_quat(rng);
    const Mat3 R = q.toRotationMatrix();
    Vec3 p_local;
    superquadric_support_point(s, R.transpose() * nu, p_local);
    const Vec3 x = corner - R * p_local + 1e-5 * nu;
    const int n = superquadric_mesh_contacts(s, x, q, mesh.V_m, mesh.F, adj, nullptr, 0, out, 16);
    INFO("trial " << trial);
    REQUIRE(n == 1);
    CHECK(int(out[0].feature) >= int(TriangleFeature::vertex_a));
    CHECK(out[0].contact.overlap_m == Approx(1e-5).epsilon(1e-6));
    CHECK(angle_between(out[0].contact.normal, -nu) < 1e-6);
    CHECK((mesh.V_m.row(mesh.F(out[0].triangle, int(out[0].feature) - int(TriangleFeature::vertex_a))).transpose() - corner)
              .norm() < 1e-12);
  }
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
