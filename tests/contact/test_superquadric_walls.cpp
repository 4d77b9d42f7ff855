// Super-quadrics against the floor plane and the cylinder wall (contact/superquadric_walls.cpp),
// against sampled surfaces and dense scans.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "superquadric_fixtures.hpp"

using namespace wearstep;
using namespace wearstep::sq_test;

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
    // The support bound decides first where it can, with the same answer.
    const SupportBound k = superquadric_support_bound(s);
    REQUIRE(superquadric_cylinder_may_touch(s, x, Rm, r_bound, R, &k) == may);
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

