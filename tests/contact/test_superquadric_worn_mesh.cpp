// Super-quadrics against a worn blade mesh (contact/superquadric_mesh.cpp): cases taken from
// mini-sq runs on the eroded blade, checked against a brute-force depth.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "superquadric_fixtures.hpp"
#include "wearstep/contact/superquadric_mesh.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "worn_ridge_case.hpp"

using namespace wearstep;

namespace {

// Depth of the deepest point of the particle's surface inside the mesh, by sampling the surface
// (radial projections of a Fibonacci sphere scaled by the semi-axes), each point signed by the
// angle-weighted pseudo-normal of its closest mesh feature (Baerentzen and Aanaes). A patch of
// a closed mesh will do where the deep points' closest features are inside the patch. Any
// translation that separates the particle from the mesh carries that point out of the mesh, so
// the overlap is at least this depth (sampling only lowers it).
double sampled_depth(const SuperQuadric& s, const Vec3& x, const Quat& q, const MatrixX3d& V, const MatrixX3i& F,
                     int samples) {
  const int nf = static_cast<int>(F.rows());
  std::vector<Vec3> fn(static_cast<std::size_t>(nf)), vn(static_cast<std::size_t>(V.rows()), Vec3::Zero());
  std::vector<Vec3> en(3 * static_cast<std::size_t>(nf));
  for (int t = 0; t < nf; ++t) {
    const Vec3 p[3] = {V.row(F(t, 0)).transpose(), V.row(F(t, 1)).transpose(), V.row(F(t, 2)).transpose()};
    const Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    fn[static_cast<std::size_t>(t)] = n;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = (p[(k + 1) % 3] - p[k]).normalized(), e2 = (p[(k + 2) % 3] - p[k]).normalized();
      vn[static_cast<std::size_t>(F(t, k))] += std::acos(std::clamp(e1.dot(e2), -1.0, 1.0)) * n;
    }
  }
  for (int t = 0; t < nf; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = F(t, k), b = F(t, (k + 1) % 3);
      Vec3 sum = fn[static_cast<std::size_t>(t)];
      for (int u = 0; u < nf; ++u)
        for (int j = 0; j < 3; ++j)
          if (F(u, j) == b && F(u, (j + 1) % 3) == a) sum += fn[static_cast<std::size_t>(u)];
      en[3 * static_cast<std::size_t>(t) + static_cast<std::size_t>(k)] = sum;
    }
  const sq_test::Mat3 R = q.normalized().toRotationMatrix();
  const double golden = pi * (3.0 - std::sqrt(5.0));
  double deepest = 0.0;
  for (int i = 0; i < samples; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / samples, r = std::sqrt(1.0 - z * z), th = golden * i;
    const Vec3 e(r * std::cos(th) * s.a_m, r * std::sin(th) * s.b_m, z * s.c_m);
    const double g = std::pow(std::abs(e.x() / s.a_m), s.m) + std::pow(std::abs(e.y() / s.b_m), s.m) +
                     std::pow(std::abs(e.z() / s.c_m), s.m);
    const Vec3 p = x + R * (e / std::pow(g, 1.0 / s.m));
    double d2 = std::numeric_limits<double>::infinity();
    Vec3 n = Vec3::Zero(), c = Vec3::Zero();
    for (int t = 0; t < nf; ++t) {
      const ClosestPoint cp =
          closest_point_on_triangle(p, V.row(F(t, 0)).transpose(), V.row(F(t, 1)).transpose(), V.row(F(t, 2)).transpose());
      if (!(cp.distance2 < d2)) continue;
      d2 = cp.distance2;
      c = cp.point;
      const int f = static_cast<int>(cp.feature);
      n = f == 0 ? fn[static_cast<std::size_t>(t)]
          : f <= 3 ? en[3 * static_cast<std::size_t>(t) + static_cast<std::size_t>(f - 1)]
                   : vn[static_cast<std::size_t>(F(t, f - 4))];
    }
    if ((p - c).dot(n) < 0.0) deepest = std::max(deepest, std::sqrt(d2));
  }
  return deepest;
}

}  // namespace

TEST_CASE("a particle straddling a worn ridge that dips along its length touches it", "[superquadric]") {
  // mini-sq window 2 on the first worn blade went unstable (13.2 m/s after 34,679 steps): blocky
  // particles straddling the leading face's top ridge near the tip sank 0.1-1 mm into it with no
  // contact at all, then were thrown out. The ridge there is worn deeper than on either side, so
  // along its length it is concave: its vertices are saddles, extreme along no normal, and the
  // ridge edges were rejected as "not genuine" for that, while the faces' support points lie
  // beyond the ridge, off every triangle of either face. This is particle 848 after 5,000 steps
  // (worn_ridge_case.hpp): 113 um into the blade by a brute-force depth, no contact before.
  using namespace worn_ridge_case;
  const int nv = static_cast<int>(sizeof(V_m) / sizeof(V_m[0]));
  const int nf = static_cast<int>(sizeof(F) / sizeof(F[0]));
  MatrixX3d V(nv, 3);
  MatrixX3i T(nf, 3);
  for (int i = 0; i < nv; ++i) V.row(i) = Vec3(V_m[i][0], V_m[i][1], V_m[i][2]).transpose();
  for (int t = 0; t < nf; ++t) T.row(t) = Eigen::Vector3i(F[t][0], F[t][1], F[t][2]).transpose();
  const SuperQuadric s{shape[0], shape[1], shape[2], shape[3]};
  const Vec3 x(x_m[0], x_m[1], x_m[2]);
  const Quat q(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]);
  const std::vector<std::int32_t> cand(std::begin(candidates), std::end(candidates));
  const MeshAdjacency adj = build_mesh_adjacency(V, T);

  const double depth = sampled_depth(s, x, q, V, T, 20000);
  REQUIRE(depth > 1e-4);

  SuperquadricMeshContact out[4];
  const int n = superquadric_mesh_contacts(s, x, q, V, T, adj, cand.data(), static_cast<int>(cand.size()), out, 4);
  REQUIRE(n == 1);
  const ShapeContact& c = out[0].contact;
  CHECK(c.overlap_m >= depth);
  CHECK(c.overlap_m < 1.3 * depth);  // (the edge's depth: 129 um)
  // Across the ridge, between the leading face's normal (+y) and the top's (+z).
  CHECK(c.normal.y() > 0.9);
  CHECK(c.normal.z() > 0.0);
  CHECK(std::abs(c.normal.x()) < 0.01);
}

TEST_CASE("a blade corner deep in a particle is found by the vertex search started from the triangle's normal",
          "[superquadric]") {
  // A vertex deep in a particle has several least depths; the point-depth search started from
  // the centre's direction can return one outside the vertex's normals (a way out sideways) and
  // the vertex was dropped. The search then runs again from the triangle's normal. Here the
  // mini-sq blade's tip corner, 254 um into a blocky particle: without the second search no
  // contact is found at all. Reference: the blade is a convex box, so the depth is the least of
  // H_A(-n) + H_box(n) over directions n, here by a scan of 400,000 directions.
  const TriangleMesh mesh = build_blade_mesh(0.02, 0.002, 0.007, 0.0001, 0.0005);
  const MeshAdjacency adj = build_mesh_adjacency(mesh.V_m, mesh.F);
  const SuperQuadric s{0.00069802188143750724, 0.00053143471158580244, 0.00044679858594986029, 5.0268948806024696};
  const Vec3 x(0.010118932521923486, 0.0014507451540808304, 0.0072324939373035243);
  const Quat q(-0.21989697626790436, -0.79161616838705118, 0.33228948020813304, 0.46322010224022586);
  const Vec3 lo(-0.01, -0.001, 0.0001), hi(0.01, 0.001, 0.0071);
  const sq_test::Mat3 R = q.toRotationMatrix();
  double depth = std::numeric_limits<double>::infinity();
  Vec3 n_ref = Vec3::Zero();
  const int directions = 400000;
  const double golden = pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / directions, r = std::sqrt(1.0 - z * z), th = golden * i;
    const Vec3 n(r * std::cos(th), r * std::sin(th), z);
    double h_box = 0.0;
    for (int k = 0; k < 3; ++k) h_box += n[k] > 0.0 ? n[k] * hi[k] : n[k] * lo[k];
    const double f = superquadric_support(s, R.transpose() * (-n)) - n.dot(x) + h_box;
    if (f < depth) {
      depth = f;
      n_ref = n;
    }
  }
  REQUIRE(depth > 2e-4);
  SuperquadricMeshContact out[16];
  const int n = superquadric_mesh_contacts(s, x, q, mesh.V_m, mesh.F, adj, nullptr, 0, out, 16);
  REQUIRE(n == 1);
  const int f = static_cast<int>(out[0].feature);
  CHECK(f >= static_cast<int>(TriangleFeature::vertex_a));
  CHECK(out[0].contact.overlap_m <= depth);  // (the scan lands above the least value)
  CHECK(out[0].contact.overlap_m > depth * (1.0 - 1e-4));
  CHECK((out[0].contact.normal - n_ref).norm() < 0.01);
}
