// Mesh improvement of a worn blade (wear/mesh_improve.hpp): slivers on a worn box raised above
// the threshold with the worn and the original surface, the feature edges and every vertex's wear
// depth unchanged; flips refused across feature edges and on bent quads; corners fixed and ridge
// vertices kept on their ridge; and what a flip does to the state's per-triangle data
// (carry_triangle_data, wear/blade_wear.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include "wearstep/core/error.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/blade_wear.hpp"
#include "wearstep/wear/mesh_features.hpp"
#include "wearstep/wear/mesh_improve.hpp"
#include "wearstep/wear/validate.hpp"
#include "wearstep/wear/wear_measures.hpp"

using namespace wearstep;

namespace {

// Positions of order 1 (a box of 8 x 4 x 3): "unchanged to rounding" is 1e-12 absolute.
constexpr double exact = 1e-12;

Vec3 vertex(const MatrixX3d& V, int i) { return V.row(i).transpose(); }

// The unworn box x in [-4, 4], y in [-2, 2], z in [1, 4], unit grid.
TriangleMesh unit_box() { return build_blade_mesh(8.0, 4.0, 3.0, 1.0, 1.0); }

int find_vertex(const MatrixX3d& V, const Vec3& p) {
  for (int i = 0; i < V.rows(); ++i)
    if ((vertex(V, i) - p).norm() < 1e-9) return i;
  FAIL("no vertex at the point");
  return -1;
}

// Every face offset inward by h: each coordinate on a box bound moves h inward.
MatrixX3d worn_box(const MatrixX3d& V0, double h) {
  const Vec3 lo = V0.colwise().minCoeff().transpose(), hi = V0.colwise().maxCoeff().transpose();
  MatrixX3d V = V0;
  for (int i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      if (V0(i, k) == lo[k]) V(i, k) += h;
      if (V0(i, k) == hi[k]) V(i, k) -= h;
    }
  return V;
}

// The worn box with slivers on its top face: two face vertices and two top ridge vertices pushed
// almost onto their neighbours, worn and original positions alike (within their planes / line).
struct SliverBox {
  MatrixX3d V, V0;
  MatrixX3i F;
  MeshFeatures features;
};
SliverBox sliver_box() {
  const TriangleMesh m = unit_box();
  SliverBox b{worn_box(m.V_m, 0.1), m.V_m, m.F, {}};
  const auto push = [&](const Vec3& at, const Vec3& by) {
    const int i = find_vertex(b.V0, at);
    b.V0.row(i) += by.transpose();
    b.V.row(i) += by.transpose();
  };
  push(Vec3(0, 0, 4), Vec3(0.85, 0.1, 0));   // face vertex toward its x neighbour
  push(Vec3(2, 1, 4), Vec3(0.05, 0.85, 0));  // face vertex toward the ridge y = 2
  push(Vec3(-2, 2, 4), Vec3(0.8, 0, 0));     // ridge vertex along its ridge
  push(Vec3(3, 2, 4), Vec3(0.8, 0, 0));      // ridge vertex toward the corner (4, 2, 4)
  b.features = detect_features(m.V_m, m.F);
  return b;
}

// Distance from p to the surface of the axis-aligned box [lo, hi] for p on or inside it.
double box_surface_distance(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  double d = INFINITY;
  for (int k = 0; k < 3; ++k) d = std::min({d, std::abs(p[k] - lo[k]), std::abs(p[k] - hi[k])});
  return d;
}

// The surface of (V, F) is the surface of the box [lo, hi]: every vertex on it, every triangle
// in one face plane with the outward normal, and the triangles of each face plane cover its area.
void check_on_box(const MatrixX3d& V, const MatrixX3i& F, const Vec3& lo, const Vec3& hi) {
  for (int i = 0; i < V.rows(); ++i) {
    const Vec3 p = vertex(V, i);
    REQUIRE(box_surface_distance(p, lo, hi) <= exact);
    for (int k = 0; k < 3; ++k) REQUIRE((p[k] >= lo[k] - exact && p[k] <= hi[k] + exact));
  }
  std::array<double, 6> area{};
  const std::vector<Vec3> av = area_vectors_m2(V, F);
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 n = av[static_cast<std::size_t>(f)].normalized();
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    REQUIRE(std::abs(std::abs(n[axis]) - 1.0) <= exact);
    const int side = n[axis] > 0 ? 1 : 0;
    const double plane = side ? hi[axis] : lo[axis];
    for (int k = 0; k < 3; ++k) REQUIRE(std::abs(V(F(f, k), axis) - plane) <= exact);
    area[static_cast<std::size_t>(2 * axis + side)] += av[static_cast<std::size_t>(f)].norm();
  }
  const Vec3 e = hi - lo;
  const std::array<double, 3> face_area{e.y() * e.z(), e.x() * e.z(), e.x() * e.y()};
  for (int k = 0; k < 6; ++k) CHECK(area[static_cast<std::size_t>(k)] == Approx(face_area[static_cast<std::size_t>(k / 2)]).epsilon(exact));
}

std::set<std::pair<int, int>> edges_of(const MatrixX3i& F) {
  std::set<std::pair<int, int>> e;
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      e.insert({std::min(a, b), std::max(a, b)});
    }
  return e;
}

}  // namespace

TEST_CASE("improve_mesh raises the slivers of a worn box above the threshold without changing the surface",
          "[wear][improve]") {
  const SliverBox b = sliver_box();
  MeshImproveOptions o;
  o.quality_threshold = 0.6;
  const double q_before = min_triangle_quality(b.V, b.F);
  REQUIRE(q_before < 0.2);  // the fixture does have slivers
  const ImprovedMesh m = improve_mesh(b.V, b.F, b.V0, b.features, o);
  INFO("flips " << m.report.flips << ", moved " << m.report.vertices_moved << ", quality " << m.report.min_quality_after);
  CHECK(m.report.min_quality_before == q_before);
  CHECK(m.report.min_quality_after == min_triangle_quality(m.V_m, m.F));
  CHECK(m.report.min_quality_after >= o.quality_threshold);
  CHECK(m.report.flips > 0);
  CHECK(m.report.vertices_moved > 0);
  // A valid solid, on the same worn box and the same original box.
  const MeshCheck check = validate_mesh(m.V_m, m.F);
  INFO(check.failed_check << " " << check.detail);
  CHECK(check.ok);
  check_on_box(m.V_m, m.F, Vec3(-3.9, -1.9, 1.1), Vec3(3.9, 1.9, 3.9));
  check_on_box(m.V_original_m, m.F, Vec3(-4, -2, 1), Vec3(4, 2, 4));
  CHECK(std::abs(m.report.volume_change_m3) <= exact);
  CHECK(std::abs(mesh_volume_m3(m.V_m, m.F) - mesh_volume_m3(b.V, b.F)) <= exact);
  // The feature edges and vertex kinds of the original blade, detected again, are the same.
  const MeshFeatures again = detect_features(m.V_original_m, m.F);
  CHECK(again.feature_edges == b.features.feature_edges);
  CHECK(again.kind == b.features.kind);
  CHECK(again.ridge_neighbours == b.features.ridge_neighbours);
  // Every vertex keeps its wear depth (the box's: 0.1 everywhere), against the brute-force
  // distance of vertex_wear_depth on the new original surface.
  const std::vector<double> d0 = vertex_wear_depth(b.V, b.V0, b.F), d1 = vertex_wear_depth(m.V_m, m.V_original_m, m.F);
  double largest = 0.0;
  for (std::size_t i = 0; i < d0.size(); ++i) largest = std::max(largest, std::abs(d1[i] - d0[i]));
  CHECK(largest <= exact);
  CHECK(m.report.max_depth_change_m <= exact);
}

TEST_CASE("improve_mesh never moves a corner and keeps ridge vertices on their ridge", "[wear][improve]") {
  const SliverBox b = sliver_box();
  MeshImproveOptions o;
  o.quality_threshold = 0.6;
  o.flip = false;  // relocation alone
  const ImprovedMesh m = improve_mesh(b.V, b.F, b.V0, b.features, o);
  REQUIRE(m.report.vertices_moved > 0);
  int ridge_moved = 0;
  for (int i = 0; i < b.V.rows(); ++i) {
    const auto kind = b.features.kind[static_cast<std::size_t>(i)];
    if (kind == VertexKind::corner) {
      CHECK(vertex(m.V_m, i) == vertex(b.V, i));
      CHECK(vertex(m.V_original_m, i) == vertex(b.V0, i));
    } else if (kind == VertexKind::ridge) {
      // On the line through its two ridge neighbours, worn and original (they are on the box's
      // straight edges, and do not move unless they are ridge vertices themselves).
      for (const auto* X : {&m.V_m, &m.V_original_m}) {
        const auto& nb = b.features.ridge_neighbours[static_cast<std::size_t>(i)];
        const Vec3 a = vertex(*X, nb[0]), c = vertex(*X, nb[1]), p = vertex(*X, i);
        CHECK((p - a).cross(c - a).norm() / (c - a).norm() <= exact);
        CHECK((p - a).dot(c - a) > 0.0);  // between them
        CHECK((p - c).dot(a - c) > 0.0);
      }
      ridge_moved += vertex(m.V_m, i) != vertex(b.V, i) ? 1 : 0;
    }
  }
  CHECK(ridge_moved > 0);  // the pushed ridge vertex went back along its ridge
  CHECK(validate_mesh(m.V_m, m.F).ok);
}

namespace {

// A box whose top face is a roof: z = 4 + tan(10 deg) (2 - |y|), a 20-degree crease along y = 0,
// with the face vertex of one crease triangle pushed to 0.1 beside the middle of its crease edge
// (unworn: V = V_original).
struct Roof {
  MatrixX3d V;
  MatrixX3i F;
  std::set<std::pair<int, int>> crease;  // the crease's edges
};
Roof roof() {
  const TriangleMesh m = unit_box();
  Roof r{m.V_m, m.F, {}};
  const double slope = std::tan(10.0 * pi / 180.0);
  for (int i = 0; i < r.V.rows(); ++i)
    if (r.V(i, 2) == 4.0) r.V(i, 2) += slope * (2.0 - std::abs(r.V(i, 1)));
  const auto on_crease = [&](int i) { return m.V_m(i, 2) == 4.0 && m.V_m(i, 1) == 0.0; };
  for (const auto& e : edges_of(r.F))
    if (on_crease(e.first) && on_crease(e.second)) r.crease.insert(e);
  for (int f = 0; f < r.F.rows(); ++f) {
    const int a = r.F(f, 0), b = r.F(f, 1), c = r.F(f, 2);
    for (const auto& [p, q, t] : {std::array{a, b, c}, std::array{b, c, a}, std::array{c, a, b}}) {
      if (!on_crease(p) || !on_crease(q) || m.V_m(t, 1) != 1.0 || std::abs(m.V_m(t, 0)) > 2.0) continue;
      r.V(t, 0) = 0.5 * (m.V_m(p, 0) + m.V_m(q, 0));
      r.V(t, 1) = 0.1;
      r.V(t, 2) = 4.0 + slope * 1.9;
      return r;
    }
  }
  FAIL("no crease triangle with a face vertex");
  return r;
}

// How many crease edges are gone after improving with these features and this dihedral limit.
int crease_edges_flipped(const Roof& r, double feature_angle_deg, double max_flip_dihedral_deg) {
  MeshImproveOptions o;
  o.quality_threshold = 0.5;
  o.relocate = false;
  o.max_flip_dihedral_deg = max_flip_dihedral_deg;
  const ImprovedMesh m = improve_mesh(r.V, r.F, r.V, detect_features(r.V, r.F, feature_angle_deg), o);
  const auto after = edges_of(m.F);
  int gone = 0;
  for (const auto& e : r.crease) gone += after.count(e) == 0 ? 1 : 0;
  return gone;
}

}  // namespace

TEST_CASE("improve_mesh flips no feature edge and no bent quad", "[wear][improve]") {
  const Roof r = roof();
  REQUIRE(r.crease.size() == 8);
  REQUIRE(min_triangle_quality(r.V, r.F) < 0.5);
  REQUIRE(validate_mesh(r.V, r.F).ok);
  // Control: a crease that is neither a feature (30 degrees) nor too bent (limit 30) is flipped
  // where that mends the sliver beside it.
  REQUIRE(crease_edges_flipped(r, 30.0, 30.0) > 0);
  // A feature edge (feature angle 5 degrees) is not, whatever the dihedral limit.
  CHECK(crease_edges_flipped(r, 5.0, 30.0) == 0);
  // Nor a 20-degree quad under a 10-degree limit.
  CHECK(crease_edges_flipped(r, 30.0, 10.0) == 0);
}

TEST_CASE("improve_mesh refuses bad options and features of another mesh", "[wear][improve]") {
  const SliverBox b = sliver_box();
  MeshImproveOptions o;
  o.quality_threshold = 1.0;
  CHECK_THROWS_AS(improve_mesh(b.V, b.F, b.V0, b.features, o), Error);
  const TriangleMesh other = build_blade_mesh(8.0, 4.0, 3.0, 1.0, 2.0);
  CHECK_THROWS_AS(improve_mesh(b.V, b.F, b.V0, detect_features(other.V_m, other.F), {}), Error);
  // A mesh above the threshold is returned as it was.
  const TriangleMesh m = unit_box();
  const ImprovedMesh same = improve_mesh(m.V_m, m.F, m.V_m, detect_features(m.V_m, m.F), {});
  CHECK(same.V_m == m.V_m);
  CHECK(same.F == m.F);
  CHECK(same.report.flips == 0);
  CHECK(same.report.rounds == 0);
}

TEST_CASE("carry_triangle_data moves a flipped triangle's wall contacts to the new triangle under the particle",
          "[wear][improve]") {
  const SliverBox b = sliver_box();
  MeshImproveOptions o;
  o.quality_threshold = 0.6;
  o.relocate = false;
  const ImprovedMesh m = improve_mesh(b.V, b.F, b.V0, b.features, o);
  REQUIRE(!m.report.flip_groups.empty());
  const std::vector<std::int32_t>& group = m.report.flip_groups.front();
  REQUIRE(group.size() >= 2);

  // One particle above the centroid of each new triangle of the group, each with a blade contact
  // recorded on the group's first triangle (its triangle before the flip), plus a floor contact
  // and one blade contact on a triangle no flip touched. The blade is turned by 0.3 rad.
  State s;
  s.blade.angle_rad = 0.3;
  s.blade.V_m = b.V;
  s.blade.F = b.F;
  s.blade.V_original_m = b.V0;
  const Eigen::AngleAxisd to_bowl(0.3, Vec3::UnitZ());
  std::int32_t untouched = 0;
  while (std::any_of(m.report.flip_groups.begin(), m.report.flip_groups.end(), [&](const auto& g) {
           return std::find(g.begin(), g.end(), untouched) != g.end();
         }))
    ++untouched;
  const std::size_t n = group.size() + 1;
  s.particles.resize(n);
  for (std::size_t p = 0; p < n; ++p) s.particles.id[p] = static_cast<std::int64_t>(p);
  WallHistory& W = s.wall_history;
  const auto add = [&](std::int64_t p, WallKind k, std::int32_t tri, double tag) {
    W.particle_id.push_back(p);
    W.wall.push_back(static_cast<std::int32_t>(k));
    W.triangle.push_back(tri);
    W.normal.push_back(Vec3(0, 0, 1));
    W.xi_m.push_back(Vec3(tag, 0, 0));
  };
  for (std::size_t k = 0; k < group.size(); ++k) {
    // Off the triangle along its normal (the group may lie on a side face).
    const Vec3 normal = area_vectors_m2(m.V_m, m.F)[static_cast<std::size_t>(group[k])].normalized();
    const Vec3 above = triangle_centroid_m(m.V_m, m.F, group[k]) + 0.7 * normal;
    s.particles.x_m[k] = to_bowl * above;
    add(static_cast<std::int64_t>(k), WallKind::floor, -1, 1.0);
    // Recorded on the group's triangle of highest index: the triangle it names is now elsewhere.
    add(static_cast<std::int64_t>(k), WallKind::blade, group.back(), 2.0 + static_cast<double>(k));
  }
  s.particles.x_m[n - 1] = to_bowl * (triangle_centroid_m(m.V_m, m.F, untouched) +
                                      0.7 * area_vectors_m2(m.V_m, m.F)[static_cast<std::size_t>(untouched)].normalized());
  add(static_cast<std::int64_t>(n - 1), WallKind::blade, untouched, 9.0);

  // Tallies and depths with distinct values per triangle.
  const auto nf = static_cast<std::size_t>(b.F.rows());
  s.tally.resize(nf);
  s.wear.last_depth_m.assign(nf, 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    s.tally.shear_energy_J[f] = 1.0 + static_cast<double>(f);
    s.tally.contact_steps[f] = static_cast<std::int64_t>(3 * f + 1);
    s.wear.last_depth_m[f] = 1e-4 * static_cast<double>(f % 7);
  }
  const Tally before = s.tally;
  const std::vector<double> depth_before = s.wear.last_depth_m;

  carry_triangle_data(s, b.V, b.F, m);

  // Each particle's blade contact now names the new triangle right under it; the floor contacts,
  // the untouched contact, normals and springs are as they were, and the rows are sorted.
  REQUIRE(W.size() == 2 * group.size() + 1);
  for (std::size_t h = 0; h < W.size(); ++h) {
    if (h > 0)
      CHECK(std::tuple(W.particle_id[h - 1], W.wall[h - 1], W.triangle[h - 1]) <=
            std::tuple(W.particle_id[h], W.wall[h], W.triangle[h]));
    const auto p = static_cast<std::size_t>(W.particle_id[h]);
    if (W.wall[h] == static_cast<std::int32_t>(WallKind::floor)) {
      CHECK(W.triangle[h] == -1);
      CHECK(W.xi_m[h].x() == 1.0);
    } else if (p == n - 1) {
      CHECK(W.triangle[h] == untouched);
      CHECK(W.xi_m[h].x() == 9.0);
    } else {
      CHECK(W.triangle[h] == group[p]);
      CHECK(W.xi_m[h].x() == 2.0 + static_cast<double>(p));
      CHECK(W.normal[h] == Vec3(0, 0, 1));
    }
  }
  // The tally: outside the flip groups untouched; inside, each group's total kept, shared by area.
  std::vector<char> in_group(nf, 0);
  for (const auto& g : m.report.flip_groups) {
    double sum_before = 0.0, sum_after = 0.0, area = 0.0, depth_area = 0.0, area_before = 0.0;
    std::int64_t steps_before = 0, steps_after = 0;
    for (const std::int32_t t : g) {
      const auto f = static_cast<std::size_t>(t);
      in_group[f] = 1;
      sum_before += before.shear_energy_J[f];
      sum_after += s.tally.shear_energy_J[f];
      steps_before += before.contact_steps[f];
      steps_after += s.tally.contact_steps[f];
      area += triangle_area_m2(m.V_m, m.F, t);
      area_before += triangle_area_m2(b.V, b.F, t);
      depth_area += depth_before[f] * triangle_area_m2(b.V, b.F, t);
    }
    CHECK(sum_after == Approx(sum_before).epsilon(1e-14));
    CHECK(steps_after == steps_before);
    for (const std::int32_t t : g) {
      const auto f = static_cast<std::size_t>(t);
      CHECK(s.tally.shear_energy_J[f] == Approx(sum_before * triangle_area_m2(m.V_m, m.F, t) / area).epsilon(1e-14));
      CHECK(s.wear.last_depth_m[f] == Approx(depth_area / area_before).epsilon(1e-14));
    }
  }
  for (std::size_t f = 0; f < nf; ++f) {
    if (in_group[f]) continue;
    CHECK(s.tally.shear_energy_J[f] == before.shear_energy_J[f]);
    CHECK(s.tally.contact_steps[f] == before.contact_steps[f]);
    CHECK(s.wear.last_depth_m[f] == depth_before[f]);
  }
}

namespace {

// A squashed column: the worn box whose end face x = 3.9 bulges inward (by up to 0.05 at
// mid-height, zero on its top and bottom ridges: a curved worn face) and whose front face
// y = 1.9 is worn in near the tip, most at mid-height and at the end, so that the ridge between
// the two (x = 3.9, y = 1.9) moves in to within 0.08 of the end face's next column of vertices
// (y = 1): the end-face triangles between them are slivers, as on mini's worn tips.
SliverBox squashed_column() {
  const TriangleMesh m = unit_box();
  SliverBox b{worn_box(m.V_m, 0.1), m.V_m, m.F, {}};
  for (int i = 0; i < b.V.rows(); ++i) {
    const double x0 = b.V0(i, 0), y0 = b.V0(i, 1), z0 = b.V0(i, 2);
    if (x0 == 4.0) b.V(i, 0) -= 0.05 * (z0 - 1.0) * (4.0 - z0) / 2.25;
    if (y0 == 2.0 && x0 >= 1.0) b.V(i, 1) -= 0.95 * std::pow((x0 - 1.0) / 3.0, 2) * std::sin(pi * (z0 - 1.0) / 3.0);
  }
  b.features = detect_features(m.V_m, m.F);
  return b;
}

// Smallest distance from p to the triangles of (V, F) (brute force over all of them).
double distance_to_mesh(const Vec3& p, const MatrixX3d& V, const MatrixX3i& F) {
  double d2 = INFINITY;
  for (int f = 0; f < F.rows(); ++f)
    d2 = std::min(d2, closest_point_on_triangle(p, vertex(V, F(f, 0)), vertex(V, F(f, 1)), vertex(V, F(f, 2))).distance2);
  return std::sqrt(d2);
}

// Smallest distance from p to the mesh's feature edges (as segments of V).
double distance_to_feature_edges(const Vec3& p, const MatrixX3d& V, const MeshFeatures& features) {
  double d = INFINITY;
  for (const auto& e : features.feature_edges) {
    const Vec3 a = vertex(V, e[0]), c = vertex(V, e[1]);
    const double t = std::clamp((p - a).dot(c - a) / (c - a).squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + t * (c - a) - p).norm());
  }
  return d;
}

}  // namespace

TEST_CASE("improve_mesh mends a squashed column beside a worn-in ridge, keeping the worn surface", "[wear][improve]") {
  const SliverBox b = squashed_column();
  REQUIRE(validate_mesh(b.V, b.F).ok);
  const double q_before = min_triangle_quality(b.V, b.F);
  REQUIRE(q_before < 0.2);  // the fixture does have slivers
  MeshImproveOptions o;      // the defaults: threshold 0.5
  const ImprovedMesh m = improve_mesh(b.V, b.F, b.V0, b.features, o);
  INFO("flips " << m.report.flips << ", moved " << m.report.vertices_moved << ", quality " << q_before << " -> "
                << m.report.min_quality_after << ", volume change " << m.report.volume_change_m3);
  CHECK(m.report.min_quality_after == min_triangle_quality(m.V_m, m.F));
  CHECK(m.report.min_quality_after >= o.quality_threshold);
  REQUIRE(m.report.vertices_moved > 0);
  const MeshCheck check = validate_mesh(m.V_m, m.F);
  INFO(check.failed_check << " " << check.detail);
  CHECK(check.ok);
  // The original surface is the original box, with the same features.
  check_on_box(m.V_original_m, m.F, Vec3(-4, -2, 1), Vec3(4, 2, 4));
  const MeshFeatures again = detect_features(m.V_original_m, m.F);
  CHECK(again.feature_edges == b.features.feature_edges);
  CHECK(again.kind == b.features.kind);
  // No triangle turned over or collapsed: each worn triangle faces its original's way and keeps
  // at least the area fraction of it.
  const std::vector<Vec3> av = area_vectors_m2(m.V_m, m.F), av0 = area_vectors_m2(m.V_original_m, m.F);
  for (std::size_t f = 0; f < av.size(); ++f) {
    CHECK(av[f].dot(av0[f]) > 0.0);
    CHECK(av[f].norm() >= o.min_area_fraction * av0[f].norm());
  }
  // Every vertex lies on the input worn surface (moved ones by projection, brute force over all
  // triangles; the mesh size is 1): ridge vertices on the input ridge lines, corners where they
  // were. The original position of a moved face vertex is the barycentric combination, in the
  // input triangle that holds its new worn position, of that triangle's original positions.
  const std::vector<double> d0 = vertex_wear_depth(b.V, b.V0, b.F), d1 = vertex_wear_depth(m.V_m, m.V_original_m, m.F);
  int moved_on_bulge = 0, ridge_moved = 0;
  double largest_depth_change = 0.0;
  for (int i = 0; i < b.V.rows(); ++i) {
    const Vec3 p = vertex(m.V_m, i), p0 = vertex(m.V_original_m, i);
    const auto kind = b.features.kind[static_cast<std::size_t>(i)];
    const bool moved = p != vertex(b.V, i);
    CHECK(distance_to_mesh(p, b.V, b.F) <= exact);
    if (kind == VertexKind::corner) {
      CHECK(!moved);
      CHECK(p0 == vertex(b.V0, i));
      continue;
    }
    if (kind == VertexKind::ridge) CHECK(distance_to_feature_edges(p, b.V, b.features) <= exact);
    if (!moved) continue;
    if (kind == VertexKind::ridge) ++ridge_moved;
    largest_depth_change = std::max(largest_depth_change, std::abs(d1[static_cast<std::size_t>(i)] - d0[static_cast<std::size_t>(i)]));
    // The wear depth, re-derived at the new point, is its distance to the original box.
    CHECK(std::abs(d1[static_cast<std::size_t>(i)] - box_surface_distance(p, Vec3(-4, -2, 1), Vec3(4, 2, 4))) <= exact);
    if (kind != VertexKind::face) continue;
    if (p.x() > 3.0 && std::abs(p.x() - 3.9) > 1e-3) ++moved_on_bulge;
    int holders = 0;
    for (int f = 0; f < b.F.rows(); ++f) {
      const Vec3 a = vertex(b.V, b.F(f, 0)), c = vertex(b.V, b.F(f, 1)), e = vertex(b.V, b.F(f, 2));
      if (std::sqrt(closest_point_on_triangle(p, a, c, e).distance2) > exact) continue;
      // Only the input triangles of the vertex's own original face count.
      const Vec3 a0 = vertex(b.V0, b.F(f, 0)), c0 = vertex(b.V0, b.F(f, 1)), e0 = vertex(b.V0, b.F(f, 2));
      if (std::abs((p0 - a0).dot(b.features.original_normal[static_cast<std::size_t>(f)])) > exact) continue;
      ++holders;
      Eigen::Matrix<double, 3, 2> E;  // barycentric coordinates of p in (a, c, e), least squares
      E << c - a, e - a;
      const Eigen::Vector2d w = E.colPivHouseholderQr().solve(p - a);
      CHECK((a0 + w[0] * (c0 - a0) + w[1] * (e0 - a0) - p0).norm() <= exact);
    }
    CHECK(holders > 0);
  }
  CHECK(moved_on_bulge > 0);  // relocation on the curved part of the end face was needed
  CHECK(ridge_moved > 0);     // and along the ridges
  CHECK(m.report.max_depth_change_m == Approx(largest_depth_change).margin(exact));
  // The volume: the change is the one reported, and small (the chord error of moving vertices
  // along faces curved by 0.05 and 0.95 over 3: 0.004 of 83 here).
  CHECK(m.report.volume_change_m3 == Approx(mesh_volume_m3(m.V_m, m.F) - mesh_volume_m3(b.V, b.F)).margin(exact));
  CHECK(std::abs(m.report.volume_change_m3) <= 1e-4 * mesh_volume_m3(b.V, b.F));
}

TEST_CASE("improve_mesh moves a ridge vertex along its curved worn ridge, its original along the straight one",
          "[wear][improve]") {
  // The worn box whose front face y = 1.9 is bowed in by 0.2 (1 - (x/4)^2), so its top and
  // bottom ridges are curved (a bend of about 1.4 degrees at each vertex); the top front ridge
  // vertex at x = 1 pushed 0.85 of the way to its neighbour at x = 2 along the worn polyline,
  // its original position as far along the original edge.
  const TriangleMesh mesh = unit_box();
  SliverBox b{worn_box(mesh.V_m, 0.1), mesh.V_m, mesh.F, detect_features(mesh.V_m, mesh.F)};
  for (int i = 0; i < b.V.rows(); ++i)
    if (b.V0(i, 1) == 2.0) b.V(i, 1) -= 0.2 * (1.0 - std::pow(b.V0(i, 0) / 4.0, 2));
  const int i = find_vertex(b.V0, Vec3(1, 2, 4)), j = find_vertex(b.V0, Vec3(2, 2, 4));
  REQUIRE(b.features.kind[static_cast<std::size_t>(i)] == VertexKind::ridge);
  b.V.row(i) += 0.85 * (b.V.row(j) - b.V.row(i));
  b.V0.row(i) += 0.85 * (b.V0.row(j) - b.V0.row(i));
  REQUIRE(validate_mesh(b.V, b.F).ok);
  REQUIRE(min_triangle_quality(b.V, b.F) < 0.3);
  MeshImproveOptions o;
  o.flip = false;  // relocation alone
  const ImprovedMesh m = improve_mesh(b.V, b.F, b.V0, b.features, o);
  INFO("moved " << m.report.vertices_moved << ", quality " << m.report.min_quality_after);
  CHECK(m.report.min_quality_after >= o.quality_threshold);
  CHECK(validate_mesh(m.V_m, m.F).ok);
  const Vec3 p = vertex(m.V_m, i), p0 = vertex(m.V_original_m, i);
  REQUIRE(p != vertex(b.V, i));
  // On the input worn ridge (it bends at its input neighbours: the move is not along a straight
  // line through them), and the original on the original straight edge y = 2, z = 4.
  CHECK(distance_to_feature_edges(p, b.V, b.features) <= exact);
  CHECK(std::abs(p0.y() - 2.0) <= exact);
  CHECK(std::abs(p0.z() - 4.0) <= exact);
  const auto& nb = b.features.ridge_neighbours[static_cast<std::size_t>(i)];
  CHECK((p0 - vertex(m.V_original_m, nb[0])).dot(vertex(m.V_original_m, nb[1]) - p0) > 0.0);
  // The original position is as far along the original segment as the worn one along the input
  // worn segment that holds it.
  for (const int n : {nb[0], nb[1]}) {
    const Vec3 a = vertex(b.V, i), c = vertex(b.V, n);
    const double t = (p - a).dot(c - a) / (c - a).squaredNorm();
    if (!(t > 0.0 && t < 1.0 && (a + t * (c - a) - p).norm() <= exact)) continue;
    CHECK((vertex(b.V0, i) + t * (vertex(b.V0, n) - vertex(b.V0, i)) - p0).norm() <= exact);
  }
  // Every other vertex on the input surface, corners where they were; the wear depths are the
  // distances to the original box, the moved vertex's re-derived at its new point.
  const std::vector<double> d1 = vertex_wear_depth(m.V_m, m.V_original_m, m.F);
  for (int k = 0; k < b.V.rows(); ++k) {
    CHECK(distance_to_mesh(vertex(m.V_m, k), b.V, b.F) <= exact);
    CHECK(std::abs(d1[static_cast<std::size_t>(k)] - box_surface_distance(vertex(m.V_m, k), Vec3(-4, -2, 1), Vec3(4, 2, 4))) <= exact);
    if (b.features.kind[static_cast<std::size_t>(k)] == VertexKind::corner) CHECK(vertex(m.V_m, k) == vertex(b.V, k));
  }
  const MeshFeatures again = detect_features(m.V_original_m, m.F);
  CHECK(again.feature_edges == b.features.feature_edges);
  CHECK(again.kind == b.features.kind);
}
