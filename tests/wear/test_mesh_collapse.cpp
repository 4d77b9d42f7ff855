// Local remesh by edge collapse (wear/mesh_collapse.hpp): a compressed strip of vertices on a
// worn box face collapsed to valid triangles on the worn surface with every original position
// on the original surface and the depths re-derived, feature edges kept; a compressed ridge
// collapsed along the ridge with its corners fixed; a collapse that would turn a triangle over
// refused; and the renumbering of per-triangle data keeping its totals (carry_collapse,
// wear/blade_wear.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <catch2/catch.hpp>

#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/blade_wear.hpp"
#include "wearstep/wear/mesh_collapse.hpp"
#include "wearstep/wear/mesh_features.hpp"
#include "wearstep/wear/validate.hpp"
#include "wearstep/wear/wear_measures.hpp"

using namespace wearstep;

namespace {

constexpr double exact = 1e-12;

Vec3 vertex(const MatrixX3d& V, int i) { return V.row(i).transpose(); }

int find_vertex(const MatrixX3d& V, const Vec3& p) {
  for (int i = 0; i < V.rows(); ++i)
    if ((vertex(V, i) - p).norm() < 1e-9) return i;
  FAIL("no vertex at the point");
  return -1;
}

// The box x in [-4, 4], y in [-2, 2], z in [1, 4], unit grid, every face worn 0.1 inward; the
// top face's own vertices worn deeper by a bump, so the worn top is not a plane.
struct Worn {
  MatrixX3d V, V0;
  MatrixX3i F;
};
Worn worn_box() {
  const TriangleMesh m = build_blade_mesh(8.0, 4.0, 3.0, 1.0, 1.0);
  Worn w{m.V_m, m.V_m, m.F};
  for (int i = 0; i < w.V.rows(); ++i) {
    const Vec3 p = vertex(w.V0, i);
    for (int k = 0; k < 3; ++k) {
      const double lo = k == 0 ? -4.0 : k == 1 ? -2.0 : 1.0, hi = k == 0 ? 4.0 : k == 1 ? 2.0 : 4.0;
      if (p[k] == lo) w.V(i, k) += 0.1;
      if (p[k] == hi) w.V(i, k) -= 0.1;
    }
    if (p.z() == 4.0 && std::abs(p.x()) < 4.0 && std::abs(p.y()) < 2.0)
      w.V(i, 2) -= 0.05 * (1.0 + std::sin(p.x()) * std::cos(p.y()));
  }
  return w;
}

double distance_to_mesh(const Vec3& p, const MatrixX3d& V, const MatrixX3i& F) {
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t < F.rows(); ++t)
    best = std::min(best, closest_point_on_triangle(p, vertex(V, F(t, 0)), vertex(V, F(t, 1)), vertex(V, F(t, 2))).distance2);
  return std::sqrt(best);
}

// Edges whose worn length is below half their original length.
std::vector<std::array<std::int32_t, 2>> compressed_edges(const Worn& w) {
  std::vector<std::array<std::int32_t, 2>> e;
  for (int t = 0; t < w.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = w.F(t, k), b = w.F(t, (k + 1) % 3);
      if (a < b && (vertex(w.V, a) - vertex(w.V, b)).norm() < 0.5 * (vertex(w.V0, a) - vertex(w.V0, b)).norm())
        e.push_back({a, b});
    }
  std::sort(e.begin(), e.end());
  return e;
}

// The worn box with the top face's column x = 1 (its three face vertices) squeezed to x = 0.1
// on the worn mesh only: the worn face compressed, the original as it was.
Worn squeezed_column() {
  Worn w = worn_box();
  for (const double y : {-1.0, 0.0, 1.0}) w.V(find_vertex(w.V0, Vec3(1.0, y, 4.0)), 0) = 0.1;
  return w;
}

}  // namespace

TEST_CASE("collapse_edges removes a compressed strip of a worn face, keeping the worn and original surfaces",
          "[wear][collapse]") {
  const Worn w = squeezed_column();
  const MeshFeatures features = detect_features(w.V0, w.F);
  const auto candidates = compressed_edges(w);
  REQUIRE(candidates.size() == 3);  // (0, y) - (0.1, y) for y = -1, 0, 1
  const CollapsedMesh m = collapse_edges(w.V, w.F, w.V0, features, candidates);

  CHECK(m.report.collapses == 3);
  CHECK(m.report.triangles_removed == 6);
  REQUIRE(m.V_m.rows() == w.V.rows() - 3);
  REQUIRE(m.F.rows() == w.F.rows() - 6);
  CHECK(m.report.min_quality_after > m.report.min_quality_before + 0.2);
  const MeshCheck check = validate_mesh(m.V_m, m.F);
  CHECK(check.ok);

  // Brute force: every vertex on the input worn surface, its original on the original surface.
  const std::vector<double> depth_in = vertex_wear_depth(w.V, w.V0, w.F);
  const std::vector<double> depth_out = vertex_wear_depth(m.V_m, m.V_original_m, m.F);
  int moved = 0;
  for (int old = 0; old < w.V.rows(); ++old) {
    const int v = m.vertex_map[static_cast<std::size_t>(old)];
    if (v < 0) continue;
    const Vec3 p = vertex(m.V_m, v), p0 = vertex(m.V_original_m, v);
    CHECK(distance_to_mesh(p, w.V, w.F) <= exact);
    CHECK(distance_to_mesh(p0, w.V0, w.F) <= exact);
    if ((p - vertex(w.V, old)).norm() == 0.0) {
      CHECK((p0 - vertex(w.V0, old)).norm() == 0.0);
      CHECK(std::abs(depth_out[static_cast<std::size_t>(v)] - depth_in[static_cast<std::size_t>(old)]) <= exact);
    } else {
      // Moved to the midpoint of a collapsed edge: worn and original alike, and (the depth to
      // the plane z = 4 is linear along the edge) the mean of its ends' depths.
      ++moved;
      bool found = false;
      for (const auto& e : candidates) {
        if ((0.5 * (vertex(w.V, e[0]) + vertex(w.V, e[1])) - p).norm() > exact) continue;
        found = true;
        CHECK((0.5 * (vertex(w.V0, e[0]) + vertex(w.V0, e[1])) - p0).norm() <= exact);
        CHECK(std::abs(depth_out[static_cast<std::size_t>(v)] -
                       0.5 * (depth_in[static_cast<std::size_t>(e[0])] + depth_in[static_cast<std::size_t>(e[1])])) <= exact);
      }
      CHECK(found);
    }
  }
  INFO("vertices moved to a midpoint: " << moved);

  // Feature edges and kinds kept; corners and ridges untouched.
  const MeshFeatures after = detect_features(m.V_original_m, m.F);
  CHECK(after.feature_edges.size() == features.feature_edges.size());
  for (int old = 0; old < w.V.rows(); ++old) {
    const int v = m.vertex_map[static_cast<std::size_t>(old)];
    if (v < 0) {
      CHECK(features.kind[static_cast<std::size_t>(old)] == VertexKind::face);
      continue;
    }
    CHECK(after.kind[static_cast<std::size_t>(v)] == features.kind[static_cast<std::size_t>(old)]);
    if (features.kind[static_cast<std::size_t>(old)] != VertexKind::face) CHECK(vertex(m.V_m, v) == vertex(w.V, old));
  }
  // The volume: what the report says, and small against the compressed strip (3 x 4 x 0.1 mm of
  // face over a bump of 0.05).
  CHECK(std::abs(m.report.volume_change_m3 - (mesh_volume_m3(m.V_m, m.F) - mesh_volume_m3(w.V, w.F))) <= 1e-12);
  CHECK(std::abs(m.report.volume_change_m3) <= 0.01);
}

TEST_CASE("collapse_edges collapses a compressed ridge along the ridge and never moves a corner", "[wear][collapse]") {
  Worn w = worn_box();
  // Top ridge y = 2: its vertex at x = 3 squeezed toward the corner x = 4, its vertex at x = -1
  // toward x = 0 (worn only).
  const int near_corner = find_vertex(w.V0, Vec3(3.0, 2.0, 4.0)), corner = find_vertex(w.V0, Vec3(4.0, 2.0, 4.0));
  const int a = find_vertex(w.V0, Vec3(-1.0, 2.0, 4.0)), b = find_vertex(w.V0, Vec3(0.0, 2.0, 4.0));
  w.V(near_corner, 0) = 3.8;
  w.V(a, 0) = -0.1;
  const MeshFeatures features = detect_features(w.V0, w.F);
  REQUIRE(features.kind[static_cast<std::size_t>(corner)] == VertexKind::corner);
  const CollapsedMesh m = collapse_edges(w.V, w.F, w.V0, features, {{near_corner, corner}, {std::min(a, b), std::max(a, b)}});
  CHECK(m.report.collapses == 2);
  CHECK(validate_mesh(m.V_m, m.F).ok);
  // The corner survives where it was; the vertex next to it is gone.
  REQUIRE(m.vertex_map[static_cast<std::size_t>(corner)] >= 0);
  CHECK(m.vertex_map[static_cast<std::size_t>(near_corner)] < 0);
  CHECK(vertex(m.V_m, m.vertex_map[static_cast<std::size_t>(corner)]) == vertex(w.V, corner));
  CHECK(vertex(m.V_original_m, m.vertex_map[static_cast<std::size_t>(corner)]) == vertex(w.V0, corner));
  // One ridge vertex of (a, b) survives, on the worn ridge segment a - b, its original on the
  // original ridge y = 2, z = 4.
  const int kept = std::max(m.vertex_map[static_cast<std::size_t>(a)], m.vertex_map[static_cast<std::size_t>(b)]);
  REQUIRE(std::min(m.vertex_map[static_cast<std::size_t>(a)], m.vertex_map[static_cast<std::size_t>(b)]) < 0);
  const Vec3 p = vertex(m.V_m, kept), p0 = vertex(m.V_original_m, kept);
  const Vec3 pa = vertex(w.V, a), pb = vertex(w.V, b);
  CHECK(((p - pa).cross(pb - pa)).norm() <= exact);
  CHECK(p0.y() == 2.0);
  CHECK(p0.z() == 4.0);
  // Two ridge segments fewer; every other feature edge and every kind kept.
  const MeshFeatures after = detect_features(m.V_original_m, m.F);
  CHECK(after.feature_edges.size() == features.feature_edges.size() - 2);
  for (int old = 0; old < w.V.rows(); ++old)
    if (const int v = m.vertex_map[static_cast<std::size_t>(old)]; v >= 0)
      CHECK(after.kind[static_cast<std::size_t>(v)] == features.kind[static_cast<std::size_t>(old)]);
}

TEST_CASE("collapse_edges refuses a collapse that would turn a triangle over, and a corner's removal",
          "[wear][collapse]") {
  const Worn plain = worn_box();
  const MeshFeatures features = detect_features(plain.V0, plain.F);
  // A top face vertex a next to the ridge vertex b: only a can go (onto b), so there is one way.
  const int a = find_vertex(plain.V0, Vec3(0.0, 1.0, 4.0)), b = find_vertex(plain.V0, Vec3(0.0, 2.0, 4.0));
  const std::array<std::int32_t, 2> edge{std::min(a, b), std::max(a, b)};
  // Control: on the worn box it collapses.
  REQUIRE(collapse_edges(plain.V, plain.F, plain.V0, features, {edge}).report.collapses == 1);

  // Move one vertex w of a's ring (worn only, in the top plane) into the wedge between the rays
  // x -> a and x -> b of its ring neighbour x: every triangle stays the right way up, but
  // triangle (a, x, w) would become (b, x, w), turned over.
  const auto up = [](const Worn& m, int t) {
    const Vec3 p = vertex(m.V, m.F(t, 0)), q = vertex(m.V, m.F(t, 1)), r = vertex(m.V, m.F(t, 2));
    const Vec3 p0 = vertex(m.V0, m.F(t, 0)), q0 = vertex(m.V0, m.F(t, 1)), r0 = vertex(m.V0, m.F(t, 2));
    return (q - p).cross(r - p).dot((q0 - p0).cross(r0 - p0)) > 0.0;
  };
  bool made = false;
  Worn bent = plain;
  for (int t = 0; t < plain.F.rows() && !made; ++t) {
    for (int k = 0; k < 3 && !made; ++k) {
      if (plain.F(t, k) != a) continue;
      const int x = plain.F(t, (k + 1) % 3), wv = plain.F(t, (k + 2) % 3);
      if (x == b || wv == b) continue;
      for (const double mu : {0.3, 0.5, 0.7, 0.9}) {
        Worn trial = plain;
        const Vec3 px = vertex(plain.V, x);
        const Vec3 target = px + mu * (0.5 * (vertex(plain.V, a) + vertex(plain.V, b)) - px);
        trial.V.row(wv) = target.transpose();
        bool valid = true;
        for (int s = 0; s < trial.F.rows(); ++s) valid = valid && up(trial, s);
        Worn after = trial;  // the collapsed triangle (b, x, w)
        after.V.row(a) = vertex(trial.V, b).transpose();
        after.V0.row(a) = vertex(trial.V0, b).transpose();
        if (valid && !up(after, t)) {
          bent = trial;
          made = true;
          break;
        }
      }
    }
  }
  REQUIRE(made);
  // Every other limit wide open, so only the turning over can refuse it; and with the same
  // limits the control still collapses.
  EdgeCollapseOptions open;
  open.min_area_fraction = 0.0;
  open.min_quality = 0.0;
  open.max_turn_deg = 89.9;
  open.max_volume_fraction = 1e9;
  REQUIRE(collapse_edges(plain.V, plain.F, plain.V0, features, {edge}, open).report.collapses == 1);
  const CollapsedMesh m = collapse_edges(bent.V, bent.F, bent.V0, features, {edge}, open);
  CHECK(m.report.collapses == 0);
  CHECK(m.report.refused == 1);
  CHECK(m.V_m == bent.V);
  CHECK(m.F == bent.F);

  // A corner is never removed: its edge to a ridge neighbour collapses only onto the corner.
  const int corner = find_vertex(plain.V0, Vec3(4.0, 2.0, 4.0)), next = find_vertex(plain.V0, Vec3(3.0, 2.0, 4.0));
  const CollapsedMesh c = collapse_edges(plain.V, plain.F, plain.V0, features, {{std::min(corner, next), std::max(corner, next)}});
  REQUIRE(c.report.collapses == 1);
  CHECK(c.vertex_map[static_cast<std::size_t>(corner)] >= 0);
  CHECK(c.vertex_map[static_cast<std::size_t>(next)] < 0);
}

TEST_CASE("collapse renumbering keeps the totals of per-triangle data and moves contacts with their triangle",
          "[wear][collapse]") {
  const Worn w = squeezed_column();
  const MeshFeatures features = detect_features(w.V0, w.F);
  const CollapsedMesh m = collapse_edges(w.V, w.F, w.V0, features, compressed_edges(w));
  REQUIRE(m.report.collapses == 3);
  const auto nf = static_cast<std::size_t>(w.F.rows()), n_new = static_cast<std::size_t>(m.F.rows());

  std::vector<double> energy(nf);
  std::vector<std::int64_t> steps(nf);
  for (std::size_t t = 0; t < nf; ++t) {
    energy[t] = 1.0 + 0.37 * static_cast<double>(t);
    steps[t] = static_cast<std::int64_t>(3 * t + 1);
  }
  const std::vector<double> e_new = renumber_triangle_sums(energy, m.triangle_map, n_new);
  const std::vector<std::int64_t> s_new = renumber_triangle_sums(steps, m.triangle_map, n_new);
  REQUIRE(e_new.size() == n_new);
  CHECK(std::accumulate(e_new.begin(), e_new.end(), 0.0) == Approx(std::accumulate(energy.begin(), energy.end(), 0.0)).epsilon(1e-14));
  CHECK(std::accumulate(s_new.begin(), s_new.end(), std::int64_t{0}) == std::accumulate(steps.begin(), steps.end(), std::int64_t{0}));
  // A removed triangle's value is on a survivor that shares its removed vertex's place: the
  // survivor it maps to holds its own value plus the removed ones.
  int removed = 0;
  for (std::size_t t = 0; t < nf; ++t) {
    if (!m.triangle_removed[t]) {
      CHECK(e_new[static_cast<std::size_t>(m.triangle_map[t])] >= energy[t]);
      continue;
    }
    ++removed;
    const auto to = static_cast<std::size_t>(m.triangle_map[t]);
    double expect = 0.0;
    for (std::size_t u = 0; u < nf; ++u)
      if (static_cast<std::size_t>(m.triangle_map[u]) == to) expect += energy[u];
    CHECK(e_new[to] == Approx(expect).epsilon(1e-14));
  }
  CHECK(removed == 6);
  CHECK_THROWS(renumber_triangle_sums(std::vector<double>(nf - 1, 1.0), m.triangle_map, n_new));

  // carry_collapse on a state: tally totals kept, contacts renumbered, duplicates dropped.
  State s;
  s.tally.shear_energy_J = energy;
  s.tally.contact_steps = steps;
  s.wear.last_depth_m = energy;
  std::size_t gone = 0;
  while (!m.triangle_removed[gone]) ++gone;
  const std::int32_t survivor_of_gone = m.triangle_map[gone];
  std::size_t own = 0;  // the surviving triangle the removed one maps to, in the old numbering
  while (m.triangle_removed[own] || m.triangle_map[own] != survivor_of_gone) ++own;
  const auto add = [&](std::int64_t id, std::int32_t wall, std::int32_t tri, double xi) {
    s.wall_history.particle_id.push_back(id);
    s.wall_history.wall.push_back(wall);
    s.wall_history.triangle.push_back(tri);
    s.wall_history.normal.push_back(Vec3::UnitZ());
    s.wall_history.xi_m.push_back(Vec3(xi, 0, 0));
  };
  const auto blade = static_cast<std::int32_t>(WallKind::blade);
  add(1, blade, static_cast<std::int32_t>(gone), 1.0);  // alone: follows its triangle
  add(2, blade, static_cast<std::int32_t>(gone), 2.0);  // beside the survivor's own: dropped
  add(2, blade, static_cast<std::int32_t>(own), 3.0);
  add(3, blade, static_cast<std::int32_t>(nf - 1), 4.0);  // far away: renumbered only
  carry_collapse(s, m.triangle_map, m.triangle_removed, n_new);
  CHECK(std::accumulate(s.tally.shear_energy_J.begin(), s.tally.shear_energy_J.end(), 0.0) ==
        Approx(std::accumulate(energy.begin(), energy.end(), 0.0)).epsilon(1e-14));
  CHECK(std::accumulate(s.tally.contact_steps.begin(), s.tally.contact_steps.end(), std::int64_t{0}) ==
        std::accumulate(steps.begin(), steps.end(), std::int64_t{0}));
  CHECK(s.wear.last_depth_m[static_cast<std::size_t>(survivor_of_gone)] == energy[own]);
  REQUIRE(s.wall_history.size() == 3);
  CHECK(s.wall_history.triangle[0] == survivor_of_gone);
  CHECK(s.wall_history.particle_id[1] == 2);
  CHECK(s.wall_history.xi_m[1].x() == 3.0);
  CHECK(s.wall_history.triangle[2] == m.triangle_map[nf - 1]);
}

namespace {

// A blade 2 x 2 x 1 mm (edge 0.5 mm) whose front (y = -1 mm) has worn 1.2 mm deep: every vertex
// squeezed in y from [-1, 1] onto [0.2, 1] mm, the column of the end, top and bottom faces next
// to the front ridges (y = -0.5 mm originally) crowded to 4 um from them, its triangles under 1%
// of their original area; and a window whose power on the front face wears it 0.25 mm more. No
// sub-step can erode that, whatever its size.
State squeezed_blade(std::vector<double>& front_power_W) {
  const TriangleMesh m = build_blade_mesh(0.002, 0.002, 0.001, 0.0, 0.0005);
  State s;
  s.blade.V_original_m = m.V_m;
  s.blade.V_m = m.V_m;
  for (int i = 0; i < m.V_m.rows(); ++i) {
    const double y0 = m.V_m(i, 1);
    s.blade.V_m(i, 1) = std::abs(y0 + 0.0005) < 1e-9 ? 0.000204 : 0.0006 + 0.4 * y0;  // -1 -> 0.2, -0.5 -> 0.204, 0 -> 0.6 mm
  }
  s.blade.F = m.F;
  const auto nf = static_cast<std::size_t>(m.F.rows());
  s.tally.resize(nf);
  s.clock.dt_s = 1e-3;
  s.clock.window_steps_total = 1000;
  s.clock.window_steps_done = 1000;
  s.clock.windows_done = 7;
  const std::vector<Vec3> av = area_vectors_m2(s.blade.V_m, s.blade.F);
  front_power_W.assign(nf, 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    if (av[f].normalized().y() < -0.999) front_power_W[f] = 1.0 * av[f].norm();  // 1 W/m^2 x area
    s.tally.shear_energy_J[f] = front_power_W[f] * 1.0;                           // a 1 s window
    s.tally.contact_steps[f] = static_cast<std::int64_t>(f);
  }
  s.wear.vertex_depth_m = vertex_wear_depth(s.blade.V_m, s.blade.V_original_m, s.blade.F);
  s.wear.last_depth_m.assign(nf, 0.0);
  return s;
}

Case squeezed_case(double min_quality) {
  Case c;
  c.wear.law = "per_area";
  c.wear.alpha_m3_per_W = 2.5e-4;  // 1 W/m^2 -> 0.25 mm
  c.wear.min_triangle_quality = min_quality;
  return c;
}

}  // namespace

TEST_CASE("erode_blade remeshes where the erosion is stuck and carries the state over", "[wear][collapse]") {
  std::vector<double> power;
  // Without the local remesh (it runs with the improvement only) the erosion cannot be made.
  {
    State s = squeezed_blade(power);
    CHECK_THROWS_WITH(erode_blade(squeezed_case(0.0), s), Catch::Matchers::Contains("however small the sub-step"));
  }
  State s = squeezed_blade(power);
  const double energy = std::accumulate(s.tally.shear_energy_J.begin(), s.tally.shear_energy_J.end(), 0.0);
  const std::int64_t steps = std::accumulate(s.tally.contact_steps.begin(), s.tally.contact_steps.end(), std::int64_t{0});
  const auto nv = s.blade.V_m.rows(), nf = s.blade.F.rows();
  const WearReport r = erode_blade(squeezed_case(0.5), s);
  INFO("remesh: " << r.remesh.collapses << " collapses in " << r.remesh.attempts << " attempts");
  CHECK(r.remesh.ran);
  CHECK(r.remesh.collapses > 0);
  CHECK(r.check.ok);
  CHECK(std::abs(r.balance.ratio - 1.0) <= 0.05);
  CHECK(s.blade.V_m.rows() == nv - r.remesh.vertices_removed);
  CHECK(s.blade.F.rows() == nf - r.remesh.triangles_removed);
  CHECK(validate_mesh(s.blade.V_m, s.blade.F).ok);
  // Every per-vertex and per-triangle array follows the new counts, the totals kept.
  CHECK(s.blade.V_original_m.rows() == s.blade.V_m.rows());
  CHECK(s.wear.vertex_depth_m.size() == static_cast<std::size_t>(s.blade.V_m.rows()));
  CHECK(s.wear.last_depth_m.size() == static_cast<std::size_t>(s.blade.F.rows()));
  CHECK(s.tally.shear_energy_J.size() == static_cast<std::size_t>(s.blade.F.rows()));
  CHECK(s.tally.shear_block_sq_J2.size() == static_cast<std::size_t>(s.blade.F.rows()));
  CHECK(std::accumulate(s.tally.shear_energy_J.begin(), s.tally.shear_energy_J.end(), 0.0) == Approx(energy).epsilon(1e-13));
  CHECK(std::accumulate(s.tally.contact_steps.begin(), s.tally.contact_steps.end(), std::int64_t{0}) == steps);
  // The features of the original mesh are still those of a box: 8 corners, 12 ridges' vertices.
  const MeshFeatures after = detect_features(s.blade.V_original_m, s.blade.F);
  CHECK(std::count(after.kind.begin(), after.kind.end(), VertexKind::corner) == 8);
  CHECK(mesh_volume_m3(s.blade.V_original_m, s.blade.F) == Approx(0.002 * 0.002 * 0.001).epsilon(1e-12));
}
