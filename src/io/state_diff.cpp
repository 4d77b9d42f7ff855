#include "wearstep/io/state_diff.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/wear/validate.hpp"

namespace wearstep {

namespace {

std::map<std::string, std::string> case_keys(const std::string& text) {
  std::map<std::string, std::string> keys;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = line.substr(1, line.size() - 2);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t"));
      s.erase(s.find_last_not_of(" \t") + 1);
      return s;
    };
    keys[section + "." + trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
  }
  return keys;
}

std::vector<std::string> ancestors(const Provenance& p) {
  std::vector<std::string> hashes;
  std::istringstream in(p.lineage);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) hashes.push_back(line.substr(0, line.find(' ')));
  return hashes;
}

double max_diff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, (a[i] - b[i]).norm());
  return m;
}

// Largest element difference of two series of records, or infinity when their lengths differ.
template <class T>
double max_series_diff(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if constexpr (std::is_arithmetic_v<T>)
      m = std::max(m, std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i])));
    else
      m = std::max(m, (a[i] - b[i]).norm());
  }
  return m;
}

}  // namespace

StateDiff compare_states(const State& a, const State& b) {
  StateDiff r;
  r.hash_a = state_content_hash(a);
  r.hash_b = state_content_hash(b);
  // Lineage relation, from the recorded ancestors.
  const auto anc_a = ancestors(a.provenance), anc_b = ancestors(b.provenance);
  const std::set<std::string> set_a(anc_a.begin(), anc_a.end()), set_b(anc_b.begin(), anc_b.end());
  if (r.hash_a == r.hash_b) r.relation = "same state";
  else if (set_b.count(r.hash_a)) r.relation = "B descends from A";
  else if (set_a.count(r.hash_b)) r.relation = "A descends from B";
  else {
    for (auto it = anc_a.rbegin(); it != anc_a.rend(); ++it)
      if (set_b.count(*it)) {
        r.common_ancestor = *it;
        break;
      }
    r.relation = r.common_ancestor.empty() ? "unrelated" : "common ancestor";
  }
  // Case.
  const auto ka = case_keys(a.case_text), kb = case_keys(b.case_text);
  std::set<std::string> keys;
  for (const auto& [k, v] : ka) keys.insert(k);
  for (const auto& [k, v] : kb) keys.insert(k);
  for (const auto& k : keys) {
    const auto ia = ka.find(k), ib = kb.find(k);
    const std::string va = ia == ka.end() ? "(absent)" : ia->second, vb = ib == kb.end() ? "(absent)" : ib->second;
    if (va != vb) r.case_changes.push_back(k + ": " + va + " -> " + vb);
  }
  // Particles, where the ids match.
  r.particles_a = a.particles.size();
  r.particles_b = b.particles.size();
  r.same_particles = a.particles.id == b.particles.id;
  if (r.same_particles) {
    r.dx = max_diff(a.particles.x_m, b.particles.x_m);
    r.dv = max_diff(a.particles.v_m_s, b.particles.v_m_s);
    r.dw = max_diff(a.particles.omega_rad_s, b.particles.omega_rad_s);
    for (std::size_t i = 0; i < a.particles.size(); ++i)
      r.dq = std::max(r.dq, particle_orientation(a.particles, i).angularDistance(particle_orientation(b.particles, i)));
  }
  // Contact histories: pairs matched by ids.
  r.pairs_a = a.pair_history.size();
  r.pairs_b = b.pair_history.size();
  r.walls_a = a.wall_history.size();
  r.walls_b = b.wall_history.size();
  for (std::size_t i = 0, j = 0; i < r.pairs_a && j < r.pairs_b;) {
    const auto ka2 = std::make_pair(a.pair_history.id_a[i], a.pair_history.id_b[i]);
    const auto kb2 = std::make_pair(b.pair_history.id_a[j], b.pair_history.id_b[j]);
    if (ka2 < kb2) ++i;
    else if (kb2 < ka2) ++j;
    else {
      ++r.pairs_common;
      r.dxi = std::max(r.dxi, (a.pair_history.xi_m[i] - b.pair_history.xi_m[j]).norm());
      if (i < a.pair_history.warm_start.size() && j < b.pair_history.warm_start.size()) {
        // Warm starts kept in different bodies' frames differ by their whole length.
        const auto& fa = a.pair_history.warm_start_frame;
        const auto& fb = b.pair_history.warm_start_frame;
        const Vec3& wa = a.pair_history.warm_start[i];
        const Vec3& wb = b.pair_history.warm_start[j];
        const bool same_frame = (i < fa.size() ? fa[i] : 0) == (j < fb.size() ? fb[j] : 0);
        r.dwarm = std::max(r.dwarm, same_frame ? (wa - wb).norm() : wa.norm() + wb.norm());
      }
      {
        // An absent gap (older file) is zero.
        const auto& ga = a.pair_history.gap_m;
        const auto& gb = b.pair_history.gap_m;
        r.dgap = std::max(r.dgap, std::abs((i < ga.size() ? ga[i] : 0.0) - (j < gb.size() ? gb[j] : 0.0)));
        const auto& sa = a.pair_history.warm_start_step;
        const auto& sb = b.pair_history.warm_start_step;
        r.dstep = std::max(r.dstep, ((i < sa.size() ? sa[i] : Vec3::Zero()) - (j < sb.size() ? sb[j] : Vec3::Zero())).norm());
      }
      ++i;
      ++j;
    }
  }
  // Wall springs, matched by particle, wall and triangle.
  {
    using Key = std::tuple<std::int64_t, std::int32_t, std::int32_t>;
    std::map<Key, std::size_t> in_b;
    const WallHistory &wa = a.wall_history, &wb = b.wall_history;
    for (std::size_t j = 0; j < wb.size(); ++j) in_b[{wb.particle_id[j], wb.wall[j], wb.triangle[j]}] = j;
    for (std::size_t i = 0; i < wa.size(); ++i) {
      const auto it = in_b.find({wa.particle_id[i], wa.wall[i], wa.triangle[i]});
      if (it == in_b.end()) continue;
      ++r.walls_common;
      r.dwall_xi = std::max(r.dwall_xi, (wa.xi_m[i] - wb.xi_m[it->second]).norm());
      r.dwall_normal = std::max(r.dwall_normal, (wa.normal[i] - wb.normal[it->second]).norm());
    }
  }
  // Tallies (shear energy per triangle).
  const auto& ea = a.tally.shear_energy_J;
  const auto& eb = b.tally.shear_energy_J;
  r.same_triangles = a.blade.F.rows() == b.blade.F.rows() && a.blade.F == b.blade.F;
  if (r.same_triangles && ea.size() == eb.size() && !ea.empty()) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    const double n = static_cast<double>(ea.size());
    for (std::size_t f = 0; f < ea.size(); ++f) {
      const double d = std::abs(ea[f] - eb[f]);
      r.tally_max = std::max(r.tally_max, d);
      r.tally_mean += d / n;
      r.tally_max_a = std::max(r.tally_max_a, ea[f]);
      sa += ea[f];
      sb += eb[f];
      saa += ea[f] * ea[f];
      sbb += eb[f] * eb[f];
      sab += ea[f] * eb[f];
    }
    const double cov = sab / n - sa * sb / (n * n);
    const double va = saa / n - sa * sa / (n * n), vb = sbb / n - sb * sb / (n * n);
    if (va > 0 && vb > 0) r.tally_corr = cov / std::sqrt(va * vb);
  }
  if (r.same_triangles) {
    const Tally &ta = a.tally, &tb = b.tally;
    for (double d : {max_series_diff(ta.slip_energy_J, tb.slip_energy_J), max_series_diff(ta.normal_impulse_N_s, tb.normal_impulse_N_s),
                     max_series_diff(ta.sliding_distance_m, tb.sliding_distance_m), max_series_diff(ta.contact_time_s, tb.contact_time_s),
                     max_series_diff(ta.contact_steps, tb.contact_steps), max_series_diff(ta.contacts_started, tb.contacts_started),
                     max_series_diff(ta.shear_block_J, tb.shear_block_J), max_series_diff(ta.shear_block_sq_J2, tb.shear_block_sq_J2),
                     std::abs(static_cast<double>(ta.blocks_done - tb.blocks_done))})
      r.tally_other_max = std::max(r.tally_other_max, d);
  }
  // Wear history and the blade series.
  {
    const WearState &wa = a.wear, &wb = b.wear;
    for (double d : {std::abs(wa.alpha_m_per_W - wb.alpha_m_per_W), std::abs(double(wa.alpha_calibrated - wb.alpha_calibrated)),
                     max_series_diff(wa.vertex_depth_m, wb.vertex_depth_m), max_series_diff(wa.last_depth_m, wb.last_depth_m),
                     max_series_diff(wa.window, wb.window), max_series_diff(wa.volume_m3, wb.volume_m3),
                     max_series_diff(wa.volume_lost_m3, wb.volume_lost_m3), max_series_diff(wa.expected_loss_m3, wb.expected_loss_m3),
                     max_series_diff(wa.max_depth_m, wb.max_depth_m), max_series_diff(wa.max_depth_at_m, wb.max_depth_at_m),
                     max_series_diff(wa.blade_power_W, wb.blade_power_W), max_series_diff(wa.substeps, wb.substeps)})
      r.wear_max = std::max(r.wear_max, d);
    const BladeSeries &sa = a.series, &sb = b.series;
    for (double d : {max_series_diff(sa.time_s, sb.time_s), max_series_diff(sa.torque_N_m, sb.torque_N_m),
                     max_series_diff(sa.power_W, sb.power_W)})
      r.series_max = std::max(r.series_max, d);
  }
  // Blade geometry.
  r.volume_a = mesh_volume_m3(a.blade.V_m, a.blade.F);
  r.volume_b = mesh_volume_m3(b.blade.V_m, b.blade.F);
  if (r.same_triangles && a.blade.V_m.rows() == b.blade.V_m.rows()) {
    r.max_vertex_move = 0.0;
    for (Eigen::Index v = 0; v < a.blade.V_m.rows(); ++v)
      r.max_vertex_move = std::max(r.max_vertex_move, (a.blade.V_m.row(v) - b.blade.V_m.row(v)).norm());
  }
  if (r.max_vertex_move != 0.0) {
    r.hausdorff = hausdorff_distance_m(a.blade.V_m, a.blade.F, b.blade.V_m, b.blade.F, 1e-7);
  } else {
    r.hausdorff = 0.0;
  }
  r.step_a = a.clock.windows_done;
  r.step_b = b.clock.windows_done;
  r.progress_a = a.clock.window_steps_total ? double(a.clock.window_steps_done) / a.clock.window_steps_total : 0.0;
  r.progress_b = b.clock.window_steps_total ? double(b.clock.window_steps_done) / b.clock.window_steps_total : 0.0;
  return r;
}

}  // namespace wearstep
