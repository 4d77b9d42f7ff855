// Super-quadrics against a worn blade mesh (contact/superquadric_mesh.cpp): cases taken from
// mini-sq runs on the eroded blade, checked against a brute-force depth.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "superquadric_fixtures.hpp"
#include "wearstep/contact/superquadric_mesh.hpp"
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
