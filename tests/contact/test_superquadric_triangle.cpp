// Super-quadrics against blade triangles and the blade mesh (contact/superquadric_triangle.cpp,
// superquadric_mesh.cpp), against exact closest points, closed forms and a direction search.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "superquadric_fixtures.hpp"
// The mesh search's shortcuts are private to src/contact/ (white-box test).
#include "../../src/contact/superquadric_search.hpp"
#include "wearstep/contact/blade_grid.hpp"
#include "wearstep/geometry/blade_mesh.hpp"

using namespace wearstep;
using namespace wearstep::sq_test;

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


TEST_CASE("triangle shortcuts never reject a triangle the full search finds touching", "[superquadric]") {
  // The mesh search's cheap rejections (sq_detail::TriangleShortcuts: the support bound on the
  // face and at the edge scan's directions, one exact query at the best of them, the last face
  // query moved to a nearby normal, the box and ellipsoid around a vertex) against the triangle
  // search without them, on fans of nearly coplanar triangles around random particles (sharing
  // one set of shortcuts, as the triangles of one particle do): the same answer wherever the full
  // search finds a contact, and apart wherever it does not. As a negative control, shortcuts
  // with the bound's factors halved (no longer a bound) must reject some touching triangles.
  std::mt19937_64 rng(97);
  int touching = 0, rejected = 0, wrongly_rejected = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const SuperQuadric s{uniform(rng, 0.5, 0.8), uniform(rng, 0.3, 0.8), uniform(rng, 0.3, 0.8),
                         trial % 5 == 0 ? 2.0 : uniform(rng, 2.5, 6)};
    const double r_bound = superquadric_bounding_radius_m(s);
    const Mat3 Rm = random_quat(rng).normalized().toRotationMatrix();
    const Vec3 x(uniform(rng, -1.0, 1.0), uniform(rng, -1.0, 1.0), uniform(rng, -0.3, 0.9));
    sq_detail::TriangleShortcuts shortcuts, broken;
    shortcuts.bound = superquadric_support_bound(s);
    broken.bound = SupportBound{0.5 * superquadric_support_bound(s).ellipsoid,
                                0.5 * superquadric_support_bound(s).octahedron};
    for (int t = 0; t < 6; ++t) {
      // Triangles of about the particle's size in and near the plane z = 0.
      Vec3 v[3];
      const Vec3 c(uniform(rng, -1.0, 1.0), uniform(rng, -1.0, 1.0), 0.0);
      for (int i = 0; i < 3; ++i) {
        const double phi = 2.0 * pi * i / 3.0 + uniform(rng, -0.4, 0.4);
        v[i] = c + uniform(rng, 0.3, 0.9) * Vec3(std::cos(phi), std::sin(phi), uniform(rng, -0.05, 0.05) * (t % 2));
      }
      sq_detail::FeatureMask mask;
      for (int k = 0; k < 3; ++k) {
        mask.edge[k] = (rng() & 3) != 0;
        mask.vertex[k] = (rng() & 3) != 0;
      }
      TriangleFeature f0, f1, f2;
      const ShapeContact c0 = sq_detail::triangle_contact(s, x, Rm, r_bound, v[0], v[1], v[2], {}, mask, f0);
      const ShapeContact c1 =
          sq_detail::triangle_contact(s, x, Rm, r_bound, v[0], v[1], v[2], {}, mask, f1, &shortcuts);
      const ShapeContact c2 = sq_detail::triangle_contact(s, x, Rm, r_bound, v[0], v[1], v[2], {}, mask, f2, &broken);
      INFO("trial " << trial << " triangle " << t << " overlap " << c0.overlap_m);
      REQUIRE(c1.touching == c0.touching);
      REQUIRE(c1.iterations == c0.iterations);
      REQUIRE(c1.used_fallback == c0.used_fallback);
      REQUIRE(c1.residual == c0.residual);
      if (c0.touching) {
        ++touching;
        CHECK(c1.overlap_m == c0.overlap_m);
        CHECK(c1.normal == c0.normal);
        CHECK(c1.point_m == c0.point_m);
        CHECK(f1 == f0);
        if (!c2.touching) ++wrongly_rejected;
      } else if (c1.overlap_m == 0.0 && c0.overlap_m != 0.0) {
        ++rejected;
      }
    }
  }
  WARN(touching << " touching, " << rejected << " apart ones rejected by the shortcuts, " << wrongly_rejected
                << " touching ones rejected by halved bounds");
  CHECK(touching > 300);
  CHECK(rejected > 200);
  CHECK(wrongly_rejected > 10);
}

TEST_CASE("a worn ridge's contact survives a neighbour vertex a fraction of a micron off the line", "[superquadric]") {
  // mini-sq window 2 (step-001.h5, the first worn blade): particle 1266 and others sank into the
  // blade's top ridge unseen, then left it at 3-14 m/s. The erosion leaves the ridge wavy, its
  // vertices 0.1-0.4 um off a line (relative 3e-4), and the ridge edge under the particle was
  // rejected as "not extreme" because its next vertex along the ridge lay 0.14 um further along
  // the normal, though nowhere near the particle; the vertices were outside the particle, so no
  // feature was left. Here: the mini-sq blade's ridge, one vertex lowered 0.2 um.
  TriangleMesh mesh = build_blade_mesh(0.02, 0.002, 0.007, 0.0001, 0.0005);
  const double top = 0.0071, side = -0.001;
  std::vector<int> ridge;
  for (int i = 0; i < mesh.V_m.rows(); ++i)
    if (std::abs(mesh.V_m(i, 1) - side) < 1e-12 && std::abs(mesh.V_m(i, 2) - top) < 1e-12 && mesh.V_m(i, 0) > 0.0005 &&
        mesh.V_m(i, 0) < 0.003)
      ridge.push_back(i);
  std::sort(ridge.begin(), ridge.end(), [&](int i, int j) { return mesh.V_m(i, 0) < mesh.V_m(j, 0); });
  REQUIRE(ridge.size() >= 3);
  const int v1 = ridge[1], v2 = ridge[2];
  const Vec3 P = 0.5 * (mesh.V_m.row(v1) + mesh.V_m.row(v2)).transpose();  // mid-edge on the ridge
  const SuperQuadric s{0.0007, 0.0006, 0.00055, 2.5};
  // Place the particle 5 um deep against the straight ridge (normals across it, by a fine scan).
  const Vec3 n0 = Vec3(0, -1, 1).normalized();
  Vec3 x = P + 0.0007 * n0;
  for (int pass = 0; pass < 4; ++pass) {
    double g_min = 1e300;
    for (int k = 0; k <= 20000; ++k) {
      const double th = 0.5 * pi * k / 20000;
      const Vec3 n(0, -std::cos(th), std::sin(th));
      g_min = std::min(g_min, superquadric_support(s, -n) + n.dot(P - x));
    }
    x += (g_min - 5e-6) * n0;
  }
  SuperquadricMeshContact out[16];
  const MeshAdjacency straight = build_mesh_adjacency(mesh.V_m, mesh.F);
  const int n_straight = superquadric_mesh_contacts(s, x, Quat::Identity(), mesh.V_m, mesh.F, straight, nullptr, 0, out, 16);
  REQUIRE(n_straight == 1);
  CHECK(out[0].contact.overlap_m == Approx(5e-6).epsilon(1e-6));
  const Vec3 normal_straight = out[0].contact.normal;

  mesh.V_m(v1, 2) -= 2e-7;  // the dent: v1's neighbours along the ridge now lie further along n
  const MeshAdjacency worn = build_mesh_adjacency(mesh.V_m, mesh.F);
  const int n_worn = superquadric_mesh_contacts(s, x, Quat::Identity(), mesh.V_m, mesh.F, worn, nullptr, 0, out, 16);
  REQUIRE(n_worn == 1);
  CHECK(std::abs(out[0].contact.overlap_m - 5e-6) < 2e-7);
  CHECK((out[0].contact.normal - normal_straight).norm() < 1e-3);
}

TEST_CASE("an edge with no normal cone still separates the particle from its triangle", "[superquadric]") {
  // Edges with no cone (concave or flat) never carry a contact, so the search visits them last,
  // only where another feature would touch: there their search may still find the direction
  // that separates the particle from the triangle. Two particles apart from a triangle, found in
  // a random search, where another edge reports a deep contact unless the cone-less edge is
  // searched; the separation is confirmed by a scan of 200,000 directions.
  struct Case {
    SuperQuadric s;
    Quat q;
    Vec3 x, v[3];
    double cone[3];
  };
  const Case cases[2] = {
      {{0.75808454587977681, 0.33306098367958387, 0.60206635783505025, 3.7196254279604597},
       Quat(0.7422671240138331, -0.41047491272997788, 0.5175167041631894, -0.11281100806047192),
       Vec3(0.46681189711609816, 0.6764848535463055, -0.28052049352718783),
       {Vec3(0.57287673336871769, 0.10495386670470896, 0.0), Vec3(-0.11194988485258962, 0.38293520401671571, 0.0),
        Vec3(-0.57924471914995412, -0.57290702983441455, 0.0)},
       {0.0, 0.0, 1.3043180104955687}},
      {{0.52647067315505047, 0.59907352613579823, 0.30486586431125012, 4.4321819144783383},
       Quat(0.61828609491577213, 0.18560682519275973, 0.27400317711463212, 0.71287773861073589),
       Vec3(-0.62867900804245347, 0.3501780370400327, -0.25588852272074031),
       {Vec3(0.59808020054743527, -0.075472189267858272, 0.0), Vec3(-0.38544924109381717, 0.49176992386117924, 0.0),
        Vec3(-0.22917644669068407, -0.27269916795207316, 0.0)},
       {0.5387542317504318, 0.0, 0.3408883635088294}},
  };
  for (const Case& c : cases) {
    const Mat3 R = c.q.normalized().toRotationMatrix();
    const double r_bound = superquadric_bounding_radius_m(c.s);
    // Apart: some direction n has the triangle's support below the particle's, h(-n) + max n . v < 0.
    double least = std::numeric_limits<double>::infinity();
    const int n_dir = 200000;
    for (int i = 0; i < n_dir; ++i) {
      const double z = 1.0 - 2.0 * (i + 0.5) / n_dir, rho = std::sqrt(1.0 - z * z);
      const double phi = i * pi * (3.0 - std::sqrt(5.0));
      const Vec3 n(rho * std::cos(phi), rho * std::sin(phi), z);
      double vmax = -std::numeric_limits<double>::infinity();
      for (const Vec3& v : c.v) vmax = std::max(vmax, n.dot(v - c.x));
      least = std::min(least, superquadric_support(c.s, R.transpose() * (-n)) + vmax);
    }
    INFO("least support difference over the scan " << least);
    REQUIRE(least < -1e-3 * r_bound);
    sq_detail::FeatureMask mask, without;
    for (int k = 0; k < 3; ++k) {
      mask.edge_cone_rad[k] = without.edge_cone_rad[k] = c.cone[k];
      without.edge[k] = c.cone[k] > 0.0;  // the cone-less edges left out
    }
    TriangleFeature f;
    CHECK_FALSE(sq_detail::triangle_contact(c.s, c.x, R, r_bound, c.v[0], c.v[1], c.v[2], {}, mask, f).touching);
    // Without them another edge reports a contact: the cone-less edge is what separates the two.
    CHECK(sq_detail::triangle_contact(c.s, c.x, R, r_bound, c.v[0], c.v[1], c.v[2], {}, without, f).touching);
  }
}
