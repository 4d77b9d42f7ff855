// The wear field (wear/wear_field.hpp, docs/physics.md section 7): the per-area law against the
// per-triangle law on one surface meshed at three resolutions, smoothing over surface discs that
// stop at sharp edges and keep each face's total, and a calibration statistic that one noisy
// triangle does not move.
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "wearstep/core/error.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/blade_wear.hpp"
#include "wearstep/wear/mesh_features.hpp"
#include "wearstep/wear/wear_field.hpp"

using namespace wearstep;

namespace {

// A box 12 x 2 x 7 mm (the blade's section, shorter), meshed at edge_m.
constexpr double kLength = 0.012, kThickness = 0.002, kHeight = 0.007;
TriangleMesh box(double edge_m) { return build_blade_mesh(kLength, kThickness, kHeight, 0.0, edge_m); }

std::vector<double> areas(const MatrixX3d& V, const MatrixX3i& F) {
  std::vector<double> a(static_cast<std::size_t>(F.rows()));
  for (std::size_t f = 0; f < a.size(); ++f) a[f] = triangle_area_m2(V, F, static_cast<int>(f));
  return a;
}

// Triangles whose outward normal is +y: the face the particles drive (the blade's front).
std::vector<bool> front(const MatrixX3d& V, const MatrixX3i& F) {
  const auto av = area_vectors_m2(V, F);
  std::vector<bool> out(av.size());
  for (std::size_t f = 0; f < av.size(); ++f) out[f] = av[f].normalized().y() > 0.999;
  return out;
}

// The box meshed at edge_m with what the tests read of it: features, areas, the front face.
struct MeshedBox {
  TriangleMesh m;
  MeshFeatures features;
  std::vector<double> a;
  std::vector<bool> on;
};
MeshedBox meshed_box(double edge_m) {
  MeshedBox b{box(edge_m), {}, {}, {}};
  b.features = detect_features(b.m.V_m, b.m.F);
  b.a = areas(b.m.V_m, b.m.F);
  b.on = front(b.m.V_m, b.m.F);
  return b;
}

// A state holding only the blade and a window's tally: what erode_blade reads.
State blade_state(const TriangleMesh& m, const std::vector<double>& power_W, double window_s) {
  State s;
  s.blade.V_m = m.V_m;
  s.blade.F = m.F;
  s.blade.V_original_m = m.V_m;
  s.tally.resize(static_cast<std::size_t>(m.F.rows()));
  s.clock.dt_s = window_s / 1000.0;
  s.clock.window_steps_total = 1000;
  s.clock.window_steps_done = 1000;
  for (std::size_t f = 0; f < power_W.size(); ++f) s.tally.shear_energy_J[f] = power_W[f] * window_s;
  s.wear.vertex_depth_m.assign(static_cast<std::size_t>(m.V_m.rows()), 0.0);
  s.wear.last_depth_m.assign(static_cast<std::size_t>(m.F.rows()), 0.0);
  return s;
}

Case wear_case(const std::string& law, double alpha) {
  Case c;
  c.wear.law = law;
  (law == "per_area" ? c.wear.alpha_m3_per_W : c.wear.alpha_m_per_W) = alpha;
  return c;
}

}  // namespace

TEST_CASE("per-area law: one uniform load on three meshes wears one depth, per-triangle depths go as the area",
          "[wear][field]") {
  // A uniform shear power per area q on the front face: W = alpha_A q whatever the mesh.
  const double q_W_m2 = 2000.0, alpha_A = 5e-9, depth = alpha_A * q_W_m2;  // 10 um
  const double alpha_T = 1e-2;  // m/W, the per-triangle law's (depth = alpha S_E)
  std::vector<double> area_front;  // one front triangle's area per mesh
  std::vector<double> depth_per_triangle;
  for (const double edge : {0.001, 0.0005, 0.00025}) {
    const MeshedBox meshed = meshed_box(edge);
    const auto& [m, features, a, on] = meshed;
    std::vector<double> power(a.size(), 0.0);
    for (std::size_t f = 0; f < a.size(); ++f)
      if (on[f]) power[f] = q_W_m2 * a[f];

    State s = blade_state(m, power, 0.5);
    const WearReport r = erode_blade(wear_case("per_area", alpha_A), s);
    CHECK(r.per_area);
    CHECK(s.wear.alpha_m3_per_W == alpha_A);
    CHECK(s.wear.alpha_m_per_W == 0.0);
    // Every front triangle's W_E and every front vertex's depth (distance to the original surface).
    double lo = 1.0, hi = 0.0;
    for (std::size_t f = 0; f < a.size(); ++f)
      if (on[f]) {
        CHECK(s.wear.last_depth_m[f] == Approx(depth).epsilon(1e-12));
      } else {
        CHECK(s.wear.last_depth_m[f] == 0.0);
      }
    // Face vertices of the front (a ridge vertex slides along the unworn face next to it, so its
    // distance to the original surface is not the depth).
    for (Eigen::Index v = 0; v < m.V_m.rows(); ++v)
      if (m.V_m(v, 1) == 0.5 * kThickness && features.kind[static_cast<std::size_t>(v)] == VertexKind::face) {
        lo = std::min(lo, s.wear.vertex_depth_m[static_cast<std::size_t>(v)]);
        hi = std::max(hi, s.wear.vertex_depth_m[static_cast<std::size_t>(v)]);
      }
    INFO("edge " << edge * 1e3 << " mm: front vertex depths " << lo << " .. " << hi << " m");
    CHECK(std::abs(lo - depth) <= 1e-9 * depth);
    CHECK(std::abs(hi - depth) <= 1e-9 * depth);
    CHECK(r.max_node_motion_m == Approx(depth).epsilon(1e-9));

    // The paper's law on the same load: each triangle's depth is alpha q A_E.
    State t = blade_state(m, power, 0.5);
    erode_blade(wear_case("per_triangle", alpha_T), t);
    const auto first = static_cast<std::size_t>(std::find(on.begin(), on.end(), true) - on.begin());
    area_front.push_back(a[first]);
    depth_per_triangle.push_back(t.wear.last_depth_m[first]);
  }
  // The meshes' front triangles differ in area by 4 and 16: so do the per-triangle depths.
  for (std::size_t k = 1; k < area_front.size(); ++k) {
    const double area_ratio = area_front[k] / area_front[0];
    CHECK(depth_per_triangle[k] / depth_per_triangle[0] == Approx(area_ratio).epsilon(1e-9));
    CHECK(area_ratio < 0.3);
  }
}

TEST_CASE("smoothing: a single hot triangle spreads within its disc, stops at a sharp edge and keeps its face's total",
          "[wear][field]") {
  const MeshedBox fine = meshed_box(0.00025);
  const auto& [m, features, a, on] = fine;
  const auto region = face_regions(m.F, features);
  CHECK(std::set<std::int32_t>(region.begin(), region.end()).size() == 6);  // the box's six faces

  // The hot triangle: on the front face, 0.3-0.45 mm below its top edge, so the disc reaches the edge.
  const double L = 0.001;
  std::int32_t hot = -1;
  for (std::size_t f = 0; f < a.size(); ++f) {
    const Vec3 c = triangle_centroid_m(m.V_m, m.F, static_cast<Eigen::Index>(f));
    if (on[f] && std::abs(c.x()) < 2e-4 && kHeight - c.z() > 3e-4 && kHeight - c.z() < 4.5e-4) {
      hot = static_cast<std::int32_t>(f);
      break;
    }
  }
  REQUIRE(hot >= 0);
  std::vector<double> power(a.size(), 0.0);
  power[static_cast<std::size_t>(hot)] = 1e-3;
  const SmoothedDensity sd = smooth_power_density(m.V_m, m.F, features, power, a, L);
  const Vec3 c_hot = triangle_centroid_m(m.V_m, m.F, hot);
  double front_total = 0.0;
  int spread_to = 0;
  bool outside_disc = false, across_edge = false, missed_near = false;
  for (std::size_t f = 0; f < a.size(); ++f) {
    const double d = (triangle_centroid_m(m.V_m, m.F, static_cast<Eigen::Index>(f)) - c_hot).norm();
    if (sd.density_W_m2[f] != 0.0) {
      ++spread_to;
      if (d > L) outside_disc = true;
      if (region[f] != region[static_cast<std::size_t>(hot)]) across_edge = true;
    } else if (on[f] && d < 0.5 * L) {
      missed_near = true;  // a disc of radius L around such a triangle holds the hot one
    }
    if (on[f]) front_total += sd.density_W_m2[f] * a[f];
  }
  INFO("the hot triangle's power reached " << spread_to << " triangles");
  CHECK(spread_to > 30);
  CHECK_FALSE(outside_disc);
  CHECK_FALSE(across_edge);  // the top face is within L of the hot triangle, but past a sharp edge
  CHECK_FALSE(missed_near);
  CHECK(front_total == Approx(1e-3).epsilon(1e-12));
  CHECK(sd.disc_triangles[static_cast<std::size_t>(hot)] > 30);

  // The walk finds a triangle's disc from its own face only: a disc never holds two regions.
  std::vector<Vec3> centroid(a.size());
  for (std::size_t f = 0; f < a.size(); ++f) centroid[f] = triangle_centroid_m(m.V_m, m.F, static_cast<Eigen::Index>(f));
  const auto disc = surface_disc(centroid, smooth_neighbours(m.F, features), hot, L);
  CHECK(disc.front() == hot);
  for (const std::int32_t g : disc) CHECK(region[static_cast<std::size_t>(g)] == region[static_cast<std::size_t>(hot)]);
}

TEST_CASE("smoothing leaves a field of constant power per area unchanged, and keeps the erosion's mass balance",
          "[wear][field]") {
  const MeshedBox medium = meshed_box(0.0005);
  const auto& [m, features, a, on] = medium;
  std::vector<double> power(a.size());
  for (std::size_t f = 0; f < a.size(); ++f) power[f] = 3.5 * a[f];
  const SmoothedDensity sd = smooth_power_density(m.V_m, m.F, features, power, a, 0.0015);
  for (std::size_t f = 0; f < a.size(); ++f) CHECK(sd.density_W_m2[f] == Approx(3.5).epsilon(1e-12));

  // A load that varies along the front face, eroded with smoothing under either law: the front
  // face keeps its tallied power, so sum W_E = alpha sum S_E (per triangle) and the volume
  // removed, sum W_E A_E, is alpha_A sum S_E (per area).
  std::vector<double> load(a.size(), 0.0);
  double tallied = 0.0;
  for (std::size_t f = 0; f < a.size(); ++f)
    if (on[f]) {
      const Vec3 c = triangle_centroid_m(m.V_m, m.F, static_cast<Eigen::Index>(f));
      load[f] = (1.0 + 40.0 * std::abs(c.x())) * 1e3 * a[f];
      tallied += load[f];
    }
  for (const std::string law : {"per_triangle", "per_area"}) {
    Case c = wear_case(law, law == "per_area" ? 5e-9 : 0.05);
    c.wear.smoothing_length_m = 0.001;
    State s = blade_state(m, load, 0.5);
    const WearReport r = erode_blade(c, s);
    double removed = 0.0;
    for (std::size_t f = 0; f < a.size(); ++f) removed += s.wear.last_depth_m[f] * (law == "per_area" ? a[f] : 1.0);
    const double expected = law == "per_area" ? 5e-9 * tallied : 0.05 * tallied;
    INFO(law);
    CHECK(removed == Approx(expected).epsilon(1e-12));
    CHECK(r.balance.ratio == Approx(1.0).margin(0.01));
  }
}

TEST_CASE("calibration: a percentile of the field is not moved by one outlier, the hottest triangle is",
          "[wear][field]") {
  // 400 triangles of areas 1..4 (cycling) with values spread over [1, 2); a brute-force
  // percentile over the area from the sorted values is the reference.
  std::vector<double> value(400), area(400);
  for (std::size_t f = 0; f < value.size(); ++f) {
    value[f] = 1.0 + std::fmod(0.618034 * static_cast<double>(f), 1.0);
    area[f] = 1.0 + static_cast<double>(f % 4);
  }
  value[7] = 0.0;  // untouched triangles do not count
  const auto brute = [&](const std::vector<double>& v, double pct) {
    std::vector<std::pair<double, double>> va;
    double total = 0.0;
    for (std::size_t f = 0; f < v.size(); ++f)
      if (v[f] > 0) {
        va.emplace_back(v[f], area[f]);
        total += area[f];
      }
    std::sort(va.begin(), va.end());
    double below = 0.0;
    for (const auto& [x, w] : va) {
      below += w;
      if (below >= pct / 100.0 * total) return x;
    }
    return va.back().first;
  };
  const CalibrationPoint p = calibration_point(value, area, "percentile", 95.0);
  CHECK(p.value == brute(value, 95.0));
  CHECK(value[static_cast<std::size_t>(p.triangle)] == p.value);
  const CalibrationPoint mx = calibration_point(value, area, "max", 95.0);

  std::vector<double> noisy = value;
  noisy[123] = 25.0;  // one triangle with twenty times the power of the rest
  const CalibrationPoint p2 = calibration_point(noisy, area, "percentile", 95.0);
  const CalibrationPoint mx2 = calibration_point(noisy, area, "max", 95.0);
  INFO("percentile " << p.value << " -> " << p2.value << ", max " << mx.value << " -> " << mx2.value);
  CHECK(std::abs(p2.value - p.value) <= 0.01 * p.value);  // the next value up at most
  CHECK(mx2.value == 25.0);
  CHECK(mx2.triangle == 123);
  CHECK(mx2.value > 10 * mx.value);
  CHECK(calibration_point(value, area, "percentile", 100.0).value == mx.value);
  CHECK(calibration_point(std::vector<double>(5, 0.0), std::vector<double>(5, 1.0), "percentile", 99).triangle == -1);
  CHECK_THROWS_AS(calibration_point(value, area, "median", 50.0), Error);
}

TEST_CASE("calibration through erode_blade: the case's statistic gets the target depth, recorded in the state",
          "[wear][field]") {
  const MeshedBox medium = meshed_box(0.0005);
  const auto& [m, features, a, on] = medium;
  std::vector<double> power(a.size(), 0.0);
  std::size_t n = 0;
  for (std::size_t f = 0; f < a.size(); ++f)
    if (on[f]) power[f] = (1.0 + 0.001 * static_cast<double>(n++ % 97)) * 1e3 * a[f];
  for (const std::string rule : {"max", "percentile"}) {
    Case c;
    c.wear.law = "per_area";
    c.wear.calibration = rule;
    c.wear.calibration_percentile = 90.0;
    c.wear.target_depth_m = 2e-5;
    State s = blade_state(m, power, 0.5);
    const WearReport r = erode_blade(c, s);
    INFO(rule);
    CHECK(r.calibrated_now);
    CHECK(s.wear.alpha_calibrated == 1);
    CHECK(s.wear.calibration_triangle == r.calibration_triangle);
    CHECK(s.wear.last_depth_m[static_cast<std::size_t>(r.calibration_triangle)] == Approx(2e-5).epsilon(1e-12));
    if (rule == "max")
      CHECK(r.max_wear_m == Approx(2e-5).epsilon(1e-12));
    else
      CHECK(r.max_wear_m > 2e-5);
  }
}

TEST_CASE("case keys: each wear law takes only its own coefficient", "[wear][field][case]") {
  const std::string mini = std::string(WEARSTEP_SOURCE_DIR) + "/cases/mini.ini";
  CHECK(read_case_file(mini).wear.law == "per_area");  // the shipped cases use the per-area law
  CHECK(read_case_file(mini, {"wear.law=per_triangle"}).wear.law == "per_triangle");
  CHECK_THROWS_WITH(read_case_file(mini, {"wear.law=per_area", "wear.alpha_m_per_W=3e-6"}),
                    Catch::Contains("wear.alpha_m_per_W") && Catch::Contains("wear.alpha_m3_per_W"));
  CHECK_THROWS_WITH(read_case_file(mini, {"wear.law=per_triangle", "wear.alpha_m3_per_W=1e-12"}),
                    Catch::Contains("wear.law = per_triangle"));
  CHECK_THROWS_WITH(read_case_file(mini, {"wear.law=per_volume"}), Catch::Contains("wear.law"));
  CHECK_THROWS_WITH(read_case_file(mini, {"wear.calibration=median"}), Catch::Contains("wear.calibration"));
  CHECK_THROWS_WITH(read_case_file(mini, {"wear.smoothing_length_m=-1"}), Catch::Contains("wear.smoothing_length_m"));
}
