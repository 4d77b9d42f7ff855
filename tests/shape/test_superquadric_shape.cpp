// Super-quadric shapes (shape/superquadric.hpp): volume, inertia, bounding radius, support
// function and its Hessian, against closed forms, quadrature and sampling (docs/physics.md section 5).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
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
#include "superquadric_fixtures.hpp"
#include "wearstep/shape/superquadric.hpp"

using namespace wearstep;
using namespace wearstep::sq_test;

namespace {

// int over the shape of x^px y^py z^pz (even powers), by nested quadrature in the first octant.
double quadrature_moment(const SuperQuadric& s, int px, int py, int pz) {
  const double m = s.m;
  auto outer = [&](double u, double) {
    const double ymax = std::pow(std::max(0.0, 1.0 - std::pow(u, m)), 1.0 / m);
    auto inner = [&](double v, double) {
      const double y = v * ymax;
      const double rest = 1.0 - std::pow(u, m) - std::pow(y, m);
      const double zmax = rest > 0.0 ? std::pow(rest, 1.0 / m) : 0.0;
      return std::pow(y, py) * std::pow(zmax, pz + 1) / (pz + 1);
    };
    return std::pow(u, px) * ymax * tanh_sinh(inner);
  };
  const double scale = std::pow(s.a_m, px + 1) * std::pow(s.b_m, py + 1) * std::pow(s.c_m, pz + 1);
  return 8.0 * scale * tanh_sinh(outer);
}

}  // namespace

TEST_CASE("super-quadric volume and inertia match the table and quadrature", "[superquadric]") {
  struct Row {
    double m, V, Ixx, Iyy, Izz;
  };
  // docs/physics.md section 5 (a, b, c = 1, 0.7, 0.5; rho = 1); inertia given to 4 decimals.
  const Row table[] = {{2, 1.46608, 0.2170, 0.3665, 0.4369}, {4, 2.26870, 0.4603, 0.7775, 0.9268},
                       {8, 2.63085, 0.6073, 1.0259, 1.2228}};
  for (const Row& r : table) {
    const SuperQuadric s{1.0, 0.7, 0.5, r.m};
    const double V = superquadric_volume_m3(s);
    const Vec3 I = superquadric_principal_inertia_kg_m2(s, 1.0);
    CHECK(V == Approx(r.V).margin(1e-5));
    CHECK(I.x() == Approx(r.Ixx).margin(5e-5));  // the table's own rounding
    CHECK(I.y() == Approx(r.Iyy).margin(5e-5));
    CHECK(I.z() == Approx(r.Izz).margin(5e-5));
    // Independent: nested tanh-sinh quadrature of the same integrals, to 1e-5 and tighter.
    const double Vq = quadrature_moment(s, 0, 0, 0);
    const double xx = quadrature_moment(s, 2, 0, 0), yy = quadrature_moment(s, 0, 2, 0), zz = quadrature_moment(s, 0, 0, 2);
    CHECK(V == Approx(Vq).epsilon(1e-8));
    CHECK(I.x() == Approx(yy + zz).epsilon(1e-7));
    CHECK(I.y() == Approx(xx + zz).epsilon(1e-7));
    CHECK(I.z() == Approx(xx + yy).epsilon(1e-7));
    // Mass scales with density.
    CHECK(superquadric_principal_inertia_kg_m2(s, 2500.0).x() == Approx(2500.0 * I.x()).epsilon(1e-14));
  }
  // Unit "cube-like" shapes: bounding radius sqrt(3) 3^(-1/m) and volume.
  const double ms[] = {2, 4, 8};
  const double R_expected[] = {1.0, 1.31607, 1.50980};
  const double V_expected[] = {4.18879, 6.48199, 7.51670};
  for (int k = 0; k < 3; ++k) {
    const SuperQuadric s{1, 1, 1, ms[k]};
    CHECK(superquadric_bounding_radius_m(s) == Approx(R_expected[k]).margin(1e-5));
    CHECK(superquadric_bounding_radius_m(s) == Approx(std::sqrt(3.0) * std::pow(3.0, -1.0 / ms[k])).epsilon(1e-14));
    CHECK(superquadric_volume_m3(s) == Approx(V_expected[k]).margin(1e-5));
  }
}

TEST_CASE("super-quadric bounding radius is the largest |x| over the surface", "[superquadric]") {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const SuperQuadric s{uniform(rng, 0.5, 2), uniform(rng, 0.5, 2), uniform(rng, 0.5, 2), uniform(rng, 2, 20)};
    const double R = superquadric_bounding_radius_m(s);
    double r_max = 0.0;
    const int n = 400;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j < 2 * n; ++j) {
        const Vec3 p = surface_point(s, -0.5 * pi + pi * i / n, -pi + pi * j / n);
        r_max = std::max(r_max, p.norm());
      }
    CHECK(r_max <= R * (1 + 1e-12));
    CHECK(r_max >= R * (1 - 1e-4));  // sampling resolution
  }
}

TEST_CASE("equivalent-volume diameter and scaling", "[superquadric]") {
  const SuperQuadric s = superquadric_from_equivalent_diameter(1.5e-3, 0.7, 0.5, 4.0);
  CHECK(superquadric_equivalent_diameter_m(s) == Approx(1.5e-3).epsilon(1e-13));
  CHECK(s.b_m / s.a_m == Approx(0.7).epsilon(1e-14));
  CHECK(s.c_m / s.a_m == Approx(0.5).epsilon(1e-14));
  CHECK(superquadric_volume_m3(s) == Approx(pi / 6.0 * std::pow(1.5e-3, 3)).epsilon(1e-13));
  const SuperQuadric sphere{0.25e-3, 0.25e-3, 0.25e-3, 2.0};
  CHECK(superquadric_equivalent_diameter_m(sphere) == Approx(0.5e-3).epsilon(1e-14));
  CHECK(is_valid(s));
  CHECK_FALSE(is_valid(SuperQuadric{1, 1, 1, 1.5}));
  CHECK_FALSE(is_valid(SuperQuadric{1, 0, 1, 4}));
}

TEST_CASE("support point lies on the surface and bounds every surface sample", "[superquadric]") {
  std::mt19937_64 rng(3);
  double worst_residual = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const SuperQuadric s{uniform(rng, 0.3, 2), uniform(rng, 0.3, 2), uniform(rng, 0.3, 2), uniform(rng, 2, 20)};
    const Vec3 d = random_unit(rng);
    Vec3 p;
    const double h = superquadric_support_point(s, d, p);
    worst_residual = std::max(worst_residual, std::abs(superquadric_inside_outside(s, p) - 1.0));
    CHECK(h == Approx(d.dot(p)).epsilon(1e-14));
    CHECK(superquadric_support(s, d) == h);
    // The normal at the support point is d.
    CHECK(angle_between(superquadric_normal(s, p), d) < 1e-9);
    // No surface sample lies further along d.
    double best = -1e300;
    for (int i = 0; i <= 60; ++i)
      for (int j = 0; j < 120; ++j) best = std::max(best, d.dot(surface_point(s, -0.5 * pi + pi * i / 60, -pi + pi * j / 60)));
    CHECK(best <= h * (1 + 1e-12));
  }
  CHECK(worst_residual < 1e-12);
  // Axis directions and m = 2 special path.
  Vec3 p;
  CHECK(superquadric_support_point(SuperQuadric{1, 0.7, 0.5, 8}, Vec3(0, 0, -2), p) == Approx(1.0));
  CHECK((p - Vec3(0, 0, -0.5)).norm() < 1e-15);
  CHECK(superquadric_support_point(SuperQuadric{1, 0.7, 0.5, 2}, Vec3(0, 3, 0), p) == Approx(2.1));
}

TEST_CASE("support Hessian matches finite differences of the support point", "[superquadric]") {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const SuperQuadric s{uniform(rng, 0.5, 2), uniform(rng, 0.5, 2), uniform(rng, 0.5, 2), uniform(rng, 2, 10)};
    const Vec3 d = random_unit(rng);
    if (d.cwiseAbs().minCoeff() < 0.05) continue;  // keep away from the face singularity
    Vec3 p;
    Mat3 H;
    superquadric_support_hessian(s, d, p, H);
    CHECK((H * d).norm() < 1e-12 * H.norm());
    const double eps = 1e-6;
    for (int j = 0; j < 3; ++j) {
      Vec3 pp, pm;
      superquadric_support_point(s, d + eps * Vec3::Unit(j), pp);
      superquadric_support_point(s, d - eps * Vec3::Unit(j), pm);
      const Vec3 fd = (pp - pm) / (2 * eps);
      CHECK((fd - H.col(j)).norm() < 1e-6 * std::max(1.0, H.norm()));
    }
  }
}

TEST_CASE("the two-body support query gives each body's single query bit for bit", "[superquadric]") {
  // The pair search evaluates both sides with superquadric_support_curvature_pair; the other callers
  // use the single query. Results must not depend on which was called: exact equality.
  std::mt19937_64 rng(11);
  auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  auto same3 = [&](const Vec3& x, const Vec3& y) { return same(x[0], y[0]) && same(x[1], y[1]) && same(x[2], y[2]); };
  double worst_h = 0.0, worst_surface = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    SuperQuadric s[2];
    Vec3 d[2];
    for (int b = 0; b < 2; ++b) {
      const int kind = static_cast<int>(rng() % 4);
      s[b] = SuperQuadric{uniform(rng, 0.3, 2), uniform(rng, 0.3, 2), uniform(rng, 0.3, 2), uniform(rng, 2.5, 8)};
      if (kind == 1) s[b].m = 2.0;  // ellipsoid path
      d[b] = uniform(rng, 0.1, 3) * random_unit(rng);
      if (kind == 2) d[b][static_cast<int>(rng() % 3)] = 0.0;         // a zero component
      if (kind == 3) d[b] = Vec3::Unit(static_cast<int>(rng() % 3));  // along an axis
      if (trial == 7 && b == 1) d[b].setZero();                       // no direction
    }
    SupportQuery q[2];
    superquadric_support_curvature_pair(s[0], d[0], s[1], d[1], q[0], q[1]);
    for (int b = 0; b < 2; ++b) {
      Vec3 p;
      SupportCurvature k;
      const double h = superquadric_support_curvature(s[b], d[b], p, k);
      CHECK(same(h, q[b].h_m));
      CHECK(same3(p, q[b].point_m));
      CHECK(same(k.coef, q[b].curvature.coef));
      CHECK(same3(k.diag, q[b].curvature.diag));
      CHECK(same3(k.sigma, q[b].curvature.sigma));
      // Equal answers could share a bug: the two-body query's answer must also be a support
      // point, on the surface, with h = d . p (h is homogeneous of degree 1 in d).
      if (d[b].norm() > 0.0) {
        const double scale = d[b].norm() * std::max({s[b].a_m, s[b].b_m, s[b].c_m});
        worst_h = std::max(worst_h, std::abs(q[b].h_m - d[b].dot(q[b].point_m)) / scale);
        worst_surface = std::max(worst_surface, std::abs(superquadric_inside_outside(s[b], q[b].point_m) - 1.0));
      } else {
        CHECK(q[b].h_m == 0.0);
      }
    }
  }
  INFO("worst |h - d . p| / (|d| max half-extent) " << worst_h << ", worst |F(p) - 1| " << worst_surface);
  CHECK(worst_h < 1e-14);
  CHECK(worst_surface < 1e-12);
}

namespace {

// The bounds' random cases: 20,000 shapes (every seventh an ellipsoid) and directions of any
// length; f(trial, shape, its SupportBound, direction).
template <class F>
void for_random_bound_cases(std::uint64_t seed, F&& f) {
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 20000; ++trial) {
    const SuperQuadric s{uniform(rng, 0.2, 1.0), uniform(rng, 0.2, 1.0), uniform(rng, 0.2, 1.0),
                         trial % 7 == 0 ? 2.0 : uniform(rng, 2.0, 12.0)};
    const SupportBound k = superquadric_support_bound(s);
    const Vec3 d = uniform(rng, 0.1, 10.0) * random_unit(rng);
    f(trial, s, k, d);
  }
}

}  // namespace

TEST_CASE("support lower bound: never above the support, exact along the axes and the diagonals", "[superquadric]") {
  // L(d) = max(||w||_2, 3^(-1/m) ||w||_1) (the ellipsoid with the shape's half-extents and the
  // box with its corners on the surface, both inside the shape): over random shapes and
  // directions never above the support function and never looser than the ellipsoid alone
  // allows (h <= ||w||_1 <= sqrt(3) ||w||_2); along a body axis (the ellipsoid's tip) and a
  // diagonal (the box's corner) it is the support to rounding.
  double worst_ratio = 1.0, least_ratio = 10.0;
  for_random_bound_cases(223, [&](int trial, const SuperQuadric& s, const SupportBound& k, const Vec3& d) {
    const double h = superquadric_support(s, d), L = superquadric_support_lower_bound(s, k, d);
    INFO("trial " << trial << " m " << s.m << " h " << h << " L " << L);
    REQUIRE(L <= h);
    REQUIRE(L > 0.0);
    worst_ratio = std::max(worst_ratio, h / L);
    least_ratio = std::min(least_ratio, h / L);
    for (int i = 0; i < 3; ++i) {
      const double ha = superquadric_support(s, Vec3::Unit(i));
      CHECK(superquadric_support_lower_bound(s, k, Vec3::Unit(i)) >= ha * (1.0 - 1e-11));
    }
    const Vec3 diag(1.0 / s.a_m, 1.0 / s.b_m, 1.0 / s.c_m);  // w = (1, 1, 1)
    CHECK(superquadric_support_lower_bound(s, k, diag) >= superquadric_support(s, diag) * (1.0 - 1e-11));
  });
  WARN("support over its lower bound: " << least_ratio << " to " << worst_ratio);
  CHECK(worst_ratio < std::sqrt(3.0));  // a bound worth testing with
  CHECK(least_ratio < 1.0 + 1e-3);      // and random directions come near the tight ones
}

TEST_CASE("support upper bound: never below the support, exact along the axes and the diagonals", "[superquadric]") {
  // The bound's three bodies (box, ellipsoid, octahedron) hold the shape: over random shapes and
  // directions it is never below the support function, and it is no looser than the worst of
  // them allows (the box's 3^(1/m) on a diagonal); along a body axis and a diagonal it is the
  // support to rounding (box and ellipsoid are tangent to the shape there).
  double worst_ratio = 1.0, least_ratio = 10.0;
  for_random_bound_cases(211, [&](int trial, const SuperQuadric& s, const SupportBound& k, const Vec3& d) {
    const double h = superquadric_support(s, d), U = superquadric_support_upper_bound(s, k, d);
    INFO("trial " << trial << " m " << s.m << " h " << h << " U " << U);
    REQUIRE(U >= h);
    worst_ratio = std::max(worst_ratio, U / h);
    least_ratio = std::min(least_ratio, U / h);
    for (int i = 0; i < 3; ++i) {
      const double ha = superquadric_support(s, Vec3::Unit(i));
      CHECK(superquadric_support_upper_bound(s, k, Vec3::Unit(i)) <= ha * (1.0 + 1e-11));
    }
    const Vec3 diag(1.0 / s.a_m, 1.0 / s.b_m, 1.0 / s.c_m);  // w = (1, 1, 1)
    CHECK(superquadric_support_upper_bound(s, k, diag) <= superquadric_support(s, diag) * (1.0 + 1e-11));
  });
  WARN("support bound over support: " << least_ratio << " to " << worst_ratio);
  CHECK(worst_ratio < 1.5);         // a bound worth testing with
  CHECK(least_ratio < 1.0 + 1e-3);  // and random directions come near the tight ones
}
