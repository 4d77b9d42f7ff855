#include "wearstep/wear/blade_wear.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>
#include <optional>
#include <tuple>

#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/sim/window.hpp"
#include "wearstep/core/format.hpp"
#include "wearstep/wear/mesh_collapse.hpp"
#include "wearstep/wear/wear_field.hpp"
#include "wearstep/wear/wear_measures.hpp"
#include "wearstep/wear/wear_law.hpp"

namespace wearstep {

namespace {

// The relative standard error (window blocks) of the shear energy the calibration rests on: the
// triangle's own, or with smoothing its disc's, the triangles' block errors taken as
// independent (neighbours share contacts, so this is a lower bound). NaN when unknown.
double calibration_relative_error(const Case& c, const State& s, const MeshFeatures& features, std::int32_t triangle) {
  const auto f = static_cast<std::size_t>(triangle);
  if (!(c.wear.smoothing_length_m > 0.0)) return shear_power_relative_error(s.tally, f);
  std::vector<Vec3> centroid(static_cast<std::size_t>(s.blade.F.rows()));
  for (std::size_t g = 0; g < centroid.size(); ++g)
    centroid[g] = triangle_centroid_m(s.blade.V_m, s.blade.F, static_cast<Eigen::Index>(g));
  const auto disc = surface_disc(centroid, smooth_neighbours(s.blade.F, features), triangle, c.wear.smoothing_length_m);
  double mean = 0.0, var = 0.0;
  for (const std::int32_t g : disc) {
    const auto gi = static_cast<std::size_t>(g);
    const double e = s.tally.shear_energy_J[gi];
    const double rse = shear_power_relative_error(s.tally, gi);
    mean += e;
    if (std::isfinite(rse)) var += (rse * e) * (rse * e);
  }
  return mean > 0.0 ? std::sqrt(var) / mean : std::nan("");
}

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

// Shares of a group's pooled sums: each new triangle's area over the group's.
std::vector<double> area_shares(const MatrixX3d& V, const MatrixX3i& F, const std::vector<std::int32_t>& group) {
  std::vector<double> share;
  double total = 0.0;
  for (const std::int32_t t : group) {
    share.push_back(triangle_area_m2(V, F, t));
    total += share.back();
  }
  for (double& w : share) w = total > 0.0 ? w / total : 1.0 / static_cast<double>(group.size());
  return share;
}

void pool_and_share(std::vector<double>& x, const std::vector<std::int32_t>& group, const std::vector<double>& share,
                    bool squares) {
  if (x.empty()) return;
  double sum = 0.0;
  for (const std::int32_t t : group) sum += x[static_cast<std::size_t>(t)];
  for (std::size_t k = 0; k < group.size(); ++k)
    x[static_cast<std::size_t>(group[k])] = sum * (squares ? share[k] * share[k] : share[k]);
}

// Integer counts: shares rounded down, the rest one by one to the largest remainders (first
// triangle of equals), so the group's total is kept.
void pool_and_share(std::vector<std::int64_t>& x, const std::vector<std::int32_t>& group,
                    const std::vector<double>& share) {
  if (x.empty()) return;
  std::int64_t sum = 0;
  for (const std::int32_t t : group) sum += x[static_cast<std::size_t>(t)];
  std::vector<std::int64_t> n(group.size());
  std::vector<double> rest(group.size());
  std::int64_t given = 0;
  for (std::size_t k = 0; k < group.size(); ++k) {
    const double exact = static_cast<double>(sum) * share[k];
    n[k] = static_cast<std::int64_t>(std::floor(exact));
    rest[k] = exact - static_cast<double>(n[k]);
    given += n[k];
  }
  while (given < sum) {
    const auto k = static_cast<std::size_t>(std::max_element(rest.begin(), rest.end()) - rest.begin());
    ++n[k];
    rest[k] = -1.0;
    ++given;
  }
  for (std::size_t k = 0; k < group.size(); ++k) x[static_cast<std::size_t>(group[k])] = n[k];
}


// The edges of F, each once as (a, b) with a < b, ascending.
std::vector<std::array<std::int32_t, 2>> mesh_edges(const MatrixX3i& F) {
  std::vector<std::array<std::int32_t, 2>> e;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = F(t, k), b = F(t, (k + 1) % 3);
      e.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

// Candidate edges for a local remesh around a triangle the erosion cannot move (centre c,
// radius): first those the erosion would shorten to less than half their length along their own
// direction (a ridge about to run over the next vertex), shortest first; then those that wear has
// compressed to less than compression times their original length, most compressed first. Edges
// anywhere that the erosion would turn around (a vertex run over) or that are crowded below 5% of
// their original length join the first group: each would stop the erosion on a later attempt.
std::vector<std::array<std::int32_t, 2>> remesh_candidates(const MatrixX3d& V, const MatrixX3d& V0, const MatrixX3i& F,
                                                           const MatrixX3d& U, const Vec3& c, double radius,
                                                           double compression) {
  std::vector<std::tuple<int, double, std::array<std::int32_t, 2>>> ranked;
  for (const auto& e : mesh_edges(F)) {
    const Vec3 a = row(V, e[0]), b = row(V, e[1]);
    const Vec3 d = b - a, d_next = d + (U.row(e[1]) - U.row(e[0])).transpose();
    const double length = d.norm(), length0 = (row(V0, e[1]) - row(V0, e[0])).norm();
    const bool in_disc = (a - c).norm() <= radius && (b - c).norm() <= radius;
    if (!in_disc) {
      if (!(d_next.dot(d) > 0.0 && length >= 0.05 * length0)) ranked.emplace_back(0, length, e);
      continue;
    }
    if (d_next.dot(d) < 0.5 * d.squaredNorm())
      ranked.emplace_back(0, length, e);
    else if (length < compression * length0)
      ranked.emplace_back(1, length / length0, e);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<std::array<std::int32_t, 2>> out;
  for (const auto& r : ranked) out.push_back(std::get<2>(r));
  return out;
}
}  // namespace

void carry_collapse(State& s, const std::vector<std::int32_t>& triangle_map,
                    const std::vector<std::uint8_t>& triangle_removed, std::size_t n_triangles) {
  Tally& T = s.tally;
  for (auto* x : {&T.shear_energy_J, &T.slip_energy_J, &T.normal_impulse_N_s, &T.sliding_distance_m,
                  &T.contact_time_s, &T.shear_block_J, &T.shear_block_sq_J2, &T.member_shear_m2_J2})
    *x = renumber_triangle_sums(*x, triangle_map, n_triangles);
  for (auto* x : {&T.contact_steps, &T.contacts_started}) *x = renumber_triangle_sums(*x, triangle_map, n_triangles);
  // The last erosion's depth: a surviving triangle keeps its own.
  std::vector<double>& d = s.wear.last_depth_m;
  if (!d.empty()) {
    std::vector<double> kept(n_triangles, 0.0);
    for (std::size_t t = 0; t < d.size(); ++t)
      if (!triangle_removed[t]) kept[static_cast<std::size_t>(triangle_map[t])] = d[t];
    d = std::move(kept);
  }
  // Wall contacts follow their triangle's data; a contact on a removed triangle whose particle
  // already touches the triangle it maps to is dropped (the survivor's own is kept).
  WallHistory& W = s.wall_history;
  const auto blade = static_cast<std::int32_t>(WallKind::blade);
  std::vector<std::tuple<std::int64_t, std::int32_t, std::int32_t, int, std::size_t>> key;  // id, wall, tri, removed, row
  for (std::size_t h = 0; h < W.size(); ++h) {
    const bool on_blade = W.wall[h] == blade;
    const auto t = static_cast<std::size_t>(W.triangle[h]);
    key.emplace_back(W.particle_id[h], W.wall[h], on_blade ? triangle_map[t] : W.triangle[h],
                     on_blade ? triangle_removed[t] : 0, h);
  }
  std::sort(key.begin(), key.end());
  WallHistory sorted;
  for (std::size_t k = 0; k < key.size(); ++k) {
    const auto& [id, wall, tri, removed, h] = key[k];
    if (k > 0 && wall == blade && std::get<0>(key[k - 1]) == id && std::get<1>(key[k - 1]) == wall && std::get<2>(key[k - 1]) == tri)
      continue;
    sorted.particle_id.push_back(id);
    sorted.wall.push_back(wall);
    sorted.triangle.push_back(tri);
    sorted.normal.push_back(W.normal[h]);
    sorted.xi_m.push_back(W.xi_m[h]);
  }
  W = std::move(sorted);
}

void carry_triangle_data(State& s, const MatrixX3d& V_before, const MatrixX3i& F_before, const ImprovedMesh& improved) {
  const auto& groups = improved.report.flip_groups;
  if (groups.empty()) return;
  const MatrixX3d& V = improved.V_m;
  const MatrixX3i& F = improved.F;
  std::vector<std::int32_t> group_of(static_cast<std::size_t>(F.rows()), -1);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const std::int32_t t : groups[g]) group_of[static_cast<std::size_t>(t)] = static_cast<std::int32_t>(g);

  // Wall contacts: to the group's triangle nearest the particle centre, in the blade frame.
  WallHistory& W = s.wall_history;
  const double c = std::cos(s.blade.angle_rad), sn = std::sin(s.blade.angle_rad);
  bool changed = false;
  for (std::size_t h = 0; h < W.size(); ++h) {
    if (W.wall[h] != static_cast<std::int32_t>(WallKind::blade)) continue;
    const std::int32_t g = group_of[static_cast<std::size_t>(W.triangle[h])];
    if (g < 0) continue;
    const Vec3& xb = s.particles.x_m[static_cast<std::size_t>(W.particle_id[h])];
    const Vec3 p(c * xb.x() + sn * xb.y(), -sn * xb.x() + c * xb.y(), xb.z());  // Rz(-angle)
    double best = INFINITY;
    std::int32_t nearest = W.triangle[h];
    for (const std::int32_t t : groups[static_cast<std::size_t>(g)]) {
      const double d2 = closest_point_on_triangle(p, row(V, F(t, 0)), row(V, F(t, 1)), row(V, F(t, 2))).distance2;
      if (d2 < best) {
        best = d2;
        nearest = t;
      }
    }
    changed = changed || nearest != W.triangle[h];
    W.triangle[h] = nearest;
  }
  if (changed) {
    std::vector<std::size_t> order(W.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::tuple(W.particle_id[a], W.wall[a], W.triangle[a]) < std::tuple(W.particle_id[b], W.wall[b], W.triangle[b]);
    });
    WallHistory sorted;
    for (const std::size_t k : order) {
      sorted.particle_id.push_back(W.particle_id[k]);
      sorted.wall.push_back(W.wall[k]);
      sorted.triangle.push_back(W.triangle[k]);
      sorted.normal.push_back(W.normal[k]);
      sorted.xi_m.push_back(W.xi_m[k]);
    }
    W = std::move(sorted);
  }

  Tally& T = s.tally;
  for (const auto& group : groups) {
    const std::vector<double> share = area_shares(V, F, group);
    for (auto* x : {&T.shear_energy_J, &T.slip_energy_J, &T.normal_impulse_N_s, &T.sliding_distance_m,
                    &T.contact_time_s, &T.shear_block_J})
      pool_and_share(*x, group, share, false);
    for (auto* x : {&T.shear_block_sq_J2, &T.member_shear_m2_J2}) pool_and_share(*x, group, share, true);
    for (auto* x : {&T.contact_steps, &T.contacts_started}) pool_and_share(*x, group, share);
    // The last erosion's depth: the group's mean, weighted by the areas it was applied to.
    std::vector<double>& d = s.wear.last_depth_m;
    if (d.empty()) continue;
    double sum = 0.0, area = 0.0;
    for (const std::int32_t t : group) {
      const double a = triangle_area_m2(V_before, F_before, t);
      sum += a * d[static_cast<std::size_t>(t)];
      area += a;
    }
    const double mean = area > 0.0 ? sum / area : 0.0;
    for (const std::int32_t t : group) d[static_cast<std::size_t>(t)] = mean;
  }
}

WearReport erode_blade(const Case& c, State& s) {
  WearReport r;
  // A tally pooled from an ensemble sums its members' equal windows (run/pool_members.hpp):
  // its means are over their summed duration, which blade_energy_J then covers too.
  r.window_s = s.clock.dt_s * static_cast<double>(s.clock.window_steps_total) *
               static_cast<double>(std::max<std::int64_t>(1, s.tally.members));
  if (!(r.window_s > 0.0)) throw Error("the window has no duration: nothing to erode");
  const std::vector<double>& energy = c.wear.driver == "slip" ? s.tally.slip_energy_J : s.tally.shear_energy_J;

  // Mean power per triangle over the window, and the field the law multiplies by its
  // coefficient: the power itself (per_triangle) or the power per unit area (per_area), either
  // as tallied or smoothed over surface discs (wear/wear_field.hpp).
  const std::vector<double> power_W = mean_power_W(energy, r.window_s);
  const MeshFeatures features = detect_features(s.blade.V_original_m, s.blade.F, c.wear.feature_angle_deg);
  const bool per_area = c.wear.law == "per_area";
  const bool smoothed = c.wear.smoothing_length_m > 0.0;
  std::vector<double> area_m2(power_W.size());
  for (std::size_t f = 0; f < area_m2.size(); ++f) area_m2[f] = triangle_area_m2(s.blade.V_m, s.blade.F, static_cast<int>(f));
  std::vector<double> field = power_W;  // the paper's law on the tally as it is
  std::vector<std::int32_t> disc_triangles;
  if (smoothed) {
    SmoothedDensity sd = smooth_power_density(s.blade.V_m, s.blade.F, features, power_W, area_m2, c.wear.smoothing_length_m);
    disc_triangles = std::move(sd.disc_triangles);
    for (std::size_t f = 0; f < field.size(); ++f) field[f] = per_area ? sd.density_W_m2[f] : sd.density_W_m2[f] * area_m2[f];
  } else if (per_area) {
    for (std::size_t f = 0; f < field.size(); ++f) field[f] = power_W[f] / area_m2[f];
  }

  // The coefficient: kept in the state once set, so later steps and forks reuse it; else the
  // case's; else calibrated so the field's calibration statistic wears target_depth_m.
  double alpha = per_area ? s.wear.alpha_m3_per_W : s.wear.alpha_m_per_W;
  if (!(alpha > 0.0)) alpha = per_area ? c.wear.alpha_m3_per_W : c.wear.alpha_m_per_W;
  if (!(alpha > 0.0)) {
    const CalibrationPoint cal = calibration_point(field, area_m2, c.wear.calibration, c.wear.calibration_percentile);
    if (!(cal.value > 0.0)) {
      throw Error("no " + c.wear.driver + " power reached the blade in this window: " +
                  (per_area ? "wear.alpha_m3_per_W" : "wear.alpha_m_per_W") + " cannot be "
                  "calibrated (give it in the case, or check that particles touch the blade)");
    }
    alpha = calibrated_alpha_m_per_W(c.wear.target_depth_m, cal.value);
    r.calibrated_now = true;
    r.calibration_triangle = cal.triangle;
    r.calibration_disc_triangles = smoothed ? disc_triangles[static_cast<std::size_t>(cal.triangle)] : 1;
    r.calibration_relative_error = calibration_relative_error(c, s, features, cal.triangle);
  }
  r.alpha = alpha;
  r.per_area = per_area;
  if (!per_area) r.alpha_m_per_W = alpha;
  const std::vector<double> depth_m = wear_depth_m(alpha, field);
  for (std::size_t f = 0; f < depth_m.size(); ++f)
    if (depth_m[f] > r.max_wear_m) {
      r.max_wear_m = depth_m[f];
      r.max_wear_triangle = static_cast<int>(f);
    }

  // Node motion on a copy; the state changes only once every check has passed. Where the
  // erosion cannot move a triangle however small the sub-step (vertices crowded where a ridge
  // runs into a compressed face), the mesh before the erosion is remeshed around it by edge
  // collapse (a full bowl with wear.min_triangle_quality > 0, as the improvement) and the
  // erosion tried again: Vc, Fc, V0c, depth and features follow the collapses, triangle_map and
  // removed carry the state's per-triangle data over once everything has passed.
  MatrixX3d Vc = s.blade.V_m, V0c = s.blade.V_original_m;
  MatrixX3i Fc = s.blade.F;
  MeshFeatures feat = features;
  std::vector<double> depth = depth_m;
  std::vector<std::int32_t> triangle_map(static_cast<std::size_t>(Fc.rows()));
  for (std::size_t t = 0; t < triangle_map.size(); ++t) triangle_map[t] = static_cast<std::int32_t>(t);
  std::vector<std::uint8_t> removed(triangle_map.size(), 0);
  const bool may_remesh = c.wear.min_triangle_quality > 0.0 && !c.bowl.half();
  MatrixX3d V;
  for (int attempt = 0;; ++attempt) {
    V = Vc;
    try {
      r.erosion = erode(V, Fc, feat, depth);
      break;
    } catch (const ErosionStuckError& e) {
      constexpr int max_attempts = 30;
      const Vec3 at = triangle_centroid_m(Vc, Fc, e.triangle);
      const auto worn_through = [&](const std::string& why) {
        return WornThroughError("the blade is worn through at " + format_mm(at) + " (blade frame) after window " +
                                    std::to_string(s.clock.windows_done) + ": " + why,
                                -1, at, 0.0, 0.0);
      };
      if (!may_remesh) throw;
      if (attempt == max_attempts)
        throw worn_through("triangle " + std::to_string(e.triangle) + " still cannot be eroded after " +
                           std::to_string(max_attempts) + " local remeshes (" + e.what() + ")");
      // Around the stuck triangle: a disc of a few times the largest move, widened and made
      // less selective (edges compressed less) on every attempt that could collapse nothing.
      const MatrixX3d U = erosion_displacement_m(Vc, Fc, feat, depth);
      double largest = 0.0;
      for (Eigen::Index i = 0; i < U.rows(); ++i) largest = std::max(largest, U.row(i).norm());
      std::vector<std::array<std::int32_t, 2>> candidates;
      CollapsedMesh m;
      for (int widen = 0; widen < 4 && m.report.collapses == 0; ++widen) {
        const double radius = (3.0 + 2.0 * widen) * largest, compression = 0.6 + 0.15 * widen;
        candidates = remesh_candidates(Vc, V0c, Fc, U, at, radius, compression);
        m = collapse_edges(Vc, Fc, V0c, feat, candidates);
      }
      if (m.report.collapses == 0)
        throw worn_through("triangle " + std::to_string(e.triangle) +
                           " cannot be eroded (it would flip however small the sub-step) and no edge collapse "
                           "around it is admissible");
      r.remesh.attempts = attempt + 1;
      r.remesh.collapses += m.report.collapses;
      r.remesh.triangles_removed += m.report.triangles_removed;
      r.remesh.volume_change_m3 += m.report.volume_change_m3;
      r.remesh.min_quality_after = m.report.min_quality_after;
      std::vector<double> kept(static_cast<std::size_t>(m.F.rows()), 0.0);
      for (std::size_t t = 0; t < depth.size(); ++t)
        if (!m.triangle_removed[t]) kept[static_cast<std::size_t>(m.triangle_map[t])] = depth[t];
      depth = std::move(kept);
      for (std::size_t t = 0; t < triangle_map.size(); ++t) {
        const auto u = static_cast<std::size_t>(triangle_map[t]);
        removed[t] = removed[t] || m.triangle_removed[u];
        triangle_map[t] = m.triangle_map[u];
      }
      Vc = std::move(m.V_m);
      Fc = std::move(m.F);
      V0c = std::move(m.V_original_m);
      const MeshFeatures before = std::move(feat);
      feat = detect_features(V0c, Fc, c.wear.feature_angle_deg);
      for (std::size_t v = 0; v < m.vertex_map.size(); ++v)
        if (m.vertex_map[v] >= 0 && feat.kind[static_cast<std::size_t>(m.vertex_map[v])] != before.kind[v])
          throw MeshRejected("remeshed blade rejected: the edge collapses changed the kind of vertex " +
                                 std::to_string(v) + " (face, ridge, corner)",
                             Vc, Fc);
    }
  }
  if (r.remesh.collapses > 0) {
    r.remesh.ran = true;
    r.remesh.vertices_removed = r.remesh.collapses;
    const MeshCheck before = validate_mesh(Vc, Fc);
    if (!before.ok)
      throw MeshRejected("remeshed blade rejected: " + before.failed_check + " (" + before.detail + ")", Vc, Fc);
  }
  r.check = validate_mesh(V, Fc);
  if (!r.check.ok) {
    throw MeshRejected("worn blade mesh rejected: " + r.check.failed_check + " (" + r.check.detail + ")", V, Fc);
  }
  r.balance = mass_balance(Vc, V, Fc, depth);
  if (r.balance.expected_m3 > 0.0 && !(std::abs(r.balance.ratio - 1.0) <= c.wear.mass_balance_tolerance)) {
    std::ostringstream o;
    o << "worn blade mesh rejected: mass balance off: volume lost " << r.balance.volume_lost_m3 * 1e9
      << " mm^3 against sum W_E A_E = " << r.balance.expected_m3 * 1e9 << " mm^3 (ratio " << r.balance.ratio
      << ", allowed 1 +- " << c.wear.mass_balance_tolerance << ", wear.mass_balance_tolerance)";
    throw MeshRejected(o.str(), V, Fc);
  }

  for (Eigen::Index v = 0; v < V.rows(); ++v)
    r.max_node_motion_m = std::max(r.max_node_motion_m, (V.row(v) - Vc.row(v)).norm());

  // Mesh improvement of the eroded mesh (a full bowl only: the half bowl pairs triangles with
  // their half-turn images, which a one-sided improvement would break).
  std::optional<ImprovedMesh> improved;
  if (c.wear.min_triangle_quality > 0.0 && !c.bowl.half() && r.erosion.min_quality < c.wear.min_triangle_quality) {
    const auto t0 = std::chrono::steady_clock::now();
    MeshImproveOptions options;
    options.quality_threshold = c.wear.min_triangle_quality;
    r.improve_ran = true;
    ImprovedMesh m;
    try {
      m = improve_mesh(V, Fc, V0c, feat, options);
    } catch (const Error& e) {
      r.improve_refusal = std::string("the improvement failed: ") + e.what();
    }
    r.improve = m.report;
    if (r.improve_refusal.empty() && (m.report.flips > 0 || m.report.vertices_moved > 0)) {
      const MeshCheck check = validate_mesh(m.V_m, m.F);
      const MeshFeatures kept = detect_features(m.V_original_m, m.F, c.wear.feature_angle_deg);
      if (!check.ok) {
        r.improve_refusal = "the improved mesh fails validation: " + check.failed_check + " (" + check.detail + ")";
      } else if (kept.feature_edges != feat.feature_edges || kept.kind != feat.kind) {
        r.improve_refusal = "the improved mesh changes the feature edges";
      } else {
        r.improve_accepted = true;
        r.check = check;
        improved = std::move(m);
      }
    }
    r.improve_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  WearState& w = s.wear;
  (per_area ? w.alpha_m3_per_W : w.alpha_m_per_W) = alpha;
  if (r.calibrated_now) {
    w.alpha_calibrated = 1;
    w.calibration_triangle = r.calibration_triangle;
    w.calibration_relative_error = r.calibration_relative_error;
  }
  if (r.remesh.ran) {
    carry_collapse(s, triangle_map, removed, static_cast<std::size_t>(Fc.rows()));
    s.blade.F = Fc;
    s.blade.V_original_m = V0c;
  }
  w.last_depth_m = depth;
  if (improved) {
    carry_triangle_data(s, V, s.blade.F, *improved);
    V = improved->V_m;
    s.blade.F = improved->F;
    s.blade.V_original_m = improved->V_original_m;
  }
  s.blade.V_m = V;
  w.vertex_depth_m = vertex_wear_depth(s.blade.V_m, s.blade.V_original_m, s.blade.F);
  for (std::size_t v = 0; v < w.vertex_depth_m.size(); ++v) {
    if (w.vertex_depth_m[v] > r.max_vertex_depth_m) {
      r.max_vertex_depth_m = w.vertex_depth_m[v];
      r.max_vertex_depth_at_m = s.blade.V_m.row(static_cast<Eigen::Index>(v)).transpose();
    }
  }
  w.window.push_back(s.clock.windows_done);
  w.volume_m3.push_back(mesh_volume_m3(s.blade.V_m, s.blade.F));
  w.volume_lost_m3.push_back(r.balance.volume_lost_m3);
  w.expected_loss_m3.push_back(r.balance.expected_m3);
  w.max_depth_m.push_back(r.max_vertex_depth_m);
  w.max_depth_at_m.push_back(r.max_vertex_depth_at_m);
  w.blade_power_W.push_back(s.clock.blade_energy_J / r.window_s);
  w.substeps.push_back(r.erosion.substeps);
  w.max_node_motion_m.push_back(r.max_node_motion_m);
  return r;
}

}  // namespace wearstep
