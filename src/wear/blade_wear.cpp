#include "wearstep/wear/blade_wear.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/sim/window.hpp"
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

}  // namespace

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

  // Node motion on a copy; the state changes only once every check has passed.
  MatrixX3d V = s.blade.V_m;
  r.erosion = erode(V, s.blade.F, features, depth_m);
  r.check = validate_mesh(V, s.blade.F);
  if (!r.check.ok) {
    throw MeshRejected("worn blade mesh rejected: " + r.check.failed_check + " (" + r.check.detail + ")", V, s.blade.F);
  }
  r.balance = mass_balance(s.blade.V_m, V, s.blade.F, depth_m);
  if (r.balance.expected_m3 > 0.0 && !(std::abs(r.balance.ratio - 1.0) <= c.wear.mass_balance_tolerance)) {
    std::ostringstream o;
    o << "worn blade mesh rejected: mass balance off: volume lost " << r.balance.volume_lost_m3 * 1e9
      << " mm^3 against sum W_E A_E = " << r.balance.expected_m3 * 1e9 << " mm^3 (ratio " << r.balance.ratio
      << ", allowed 1 +- " << c.wear.mass_balance_tolerance << ", wear.mass_balance_tolerance)";
    throw MeshRejected(o.str(), V, s.blade.F);
  }

  for (Eigen::Index v = 0; v < V.rows(); ++v)
    r.max_node_motion_m = std::max(r.max_node_motion_m, (V.row(v) - s.blade.V_m.row(v)).norm());
  s.blade.V_m = V;
  WearState& w = s.wear;
  (per_area ? w.alpha_m3_per_W : w.alpha_m_per_W) = alpha;
  if (r.calibrated_now) {
    w.alpha_calibrated = 1;
    w.calibration_triangle = r.calibration_triangle;
    w.calibration_relative_error = r.calibration_relative_error;
  }
  w.last_depth_m = depth_m;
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
