#include "wearstep/wear/blade_wear.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/wear/wear_measures.hpp"
#include "wearstep/wear/wear_law.hpp"

namespace wearstep {

WearReport erode_blade(const Case& c, State& s) {
  WearReport r;
  // A tally pooled from an ensemble sums its members' equal windows (run/pool_members.hpp):
  // its means are over their summed duration, which blade_energy_J then covers too.
  r.window_s = s.clock.dt_s * static_cast<double>(s.clock.window_steps_total) *
               static_cast<double>(std::max<std::int64_t>(1, s.tally.members));
  if (!(r.window_s > 0.0)) throw Error("the window has no duration: nothing to erode");
  const std::vector<double>& energy = c.wear.driver == "slip" ? s.tally.slip_energy_J : s.tally.shear_energy_J;

  // Mean power per triangle over the window; its largest value fixes a calibrated alpha.
  const std::vector<double> power_W = mean_power_W(energy, r.window_s);
  const HottestTriangle hot = hottest_triangle(power_W);
  // The coefficient: kept in the state once set, so later steps and forks reuse it.
  double alpha = s.wear.alpha_m_per_W;
  if (!(alpha > 0.0)) alpha = c.wear.alpha_m_per_W;
  if (!(alpha > 0.0)) {
    if (!(hot.power_W > 0.0)) {
      throw Error("no " + c.wear.driver + " power reached the blade in this window: wear.alpha_m_per_W cannot be "
                  "calibrated (give it in the case, or check that particles touch the blade)");
    }
    alpha = calibrated_alpha_m_per_W(c.wear.target_depth_m, hot.power_W);
    r.calibrated_now = true;
  }
  r.alpha_m_per_W = alpha;
  const std::vector<double> depth_m = wear_depth_m(alpha, power_W);
  r.max_wear_m = hot.triangle >= 0 ? depth_m[static_cast<std::size_t>(hot.triangle)] : 0.0;
  r.max_wear_triangle = hot.triangle;

  // Node motion on a copy; the state changes only once every check has passed.
  const MeshFeatures features = detect_features(s.blade.V_original_m, s.blade.F, c.wear.feature_angle_deg);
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

  s.blade.V_m = V;
  WearState& w = s.wear;
  w.alpha_m_per_W = alpha;
  if (r.calibrated_now) w.alpha_calibrated = 1;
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
  return r;
}

}  // namespace wearstep
