// wearstep inspect FILE.h5 [--json]: what a checkpoint holds, for people and for scripts.
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <sstream>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/sim/diagnostics.hpp"
#include "wearstep/run/pool_members.hpp"
#include "wearstep/sim/window.hpp"

namespace po = boost::program_options;

namespace wearstep::cli {

namespace {

struct Hot {
  int triangle;
  Vec3 centroid_m;
  double shear_power_W, slip_power_W, pressure_Pa, sliding_speed_m_s;
  std::int64_t contact_steps;
  double rse_blocks, rse_members;  // relative standard error of S_E: batch means, between members
};

struct Summary {
  std::string file, content_hash;
  Case c;
  std::int64_t particles = 0;
  double window_fraction = 0.0, window_elapsed_s = 0.0;
  double pooled_s = 0.0;  // the tally's duration: elapsed, times the members of a pooled tally
  double bed_height_m = 0.0, kinetic_energy_J = 0.0;
  Overlaps overlaps;
  double mean_torque_N_m = 0.0, mean_power_W = 0.0;
  double shear_energy_J = 0.0, slip_energy_J = 0.0, normal_impulse_N_s = 0.0;
  std::int64_t contact_steps = 0, contacts_started = 0;
  std::vector<Hot> hottest;
  // Wear and statistics.
  double volume_m3 = 0.0, original_volume_m3 = 0.0;
  double last_max_wear_m = 0.0;     // largest W_E of the last erosion
  // The mesh: its smallest triangle quality, and what mesh improvement (wear.min_triangle_quality)
  // changed since step 0: triangles whose vertices differ from the unworn blade's, vertices whose
  // unworn position was moved along the original surface.
  double min_quality = 0.0;
  std::int64_t triangles_reconnected = 0, vertices_relocated = 0;
  std::int64_t vertices_collapsed = 0, triangles_collapsed = 0;  // removed by local remeshes since step 0
  std::int64_t triangles_touched = 0;
  double median_rse = NAN;          // median relative standard error of S_E over touched triangles
  double energy_share_rse_10 = NAN; // share of the shear energy on triangles with RSE < 10%
  // The same from the spread between the members of a pooled tally (NaN unless members >= 2).
  double median_rse_members = NAN, energy_share_rse_members_10 = NAN;
};

// Median of the values (none: left as it is) and the share of `total` in the energies of the
// entries below 0.1.
void median_and_share(std::vector<double> rse, const std::vector<double>& energy, double total, double& median,
                      double& share) {
  if (rse.empty()) return;
  double good = 0.0;
  for (std::size_t i = 0; i < rse.size(); ++i)
    if (rse[i] < 0.1) good += energy[i];
  std::nth_element(rse.begin(), rse.begin() + static_cast<long>(rse.size() / 2), rse.end());
  median = rse[rse.size() / 2];
  share = good / total;
}



Summary summarise(const std::string& path, const State& s) {
  Summary m;
  m.file = path;
  m.content_hash = state_content_hash(s);
  m.c = parse_case_text(s.case_text, path + " (/case)");
  m.particles = static_cast<std::int64_t>(s.particles.size());
  const auto& k = s.clock;
  m.window_fraction = k.window_steps_total > 0 ? static_cast<double>(k.window_steps_done) / k.window_steps_total : 0.0;
  m.window_elapsed_s = k.dt_s * static_cast<double>(k.window_steps_done);
  m.bed_height_m = bed_height_m(s.particles, 2.0 * m.c.particles.d_max_m);
  m.kinetic_energy_J = kinetic_energy_J(s.particles);
  m.overlaps = largest_overlaps(m.c, s);
  m.pooled_s = m.window_elapsed_s * static_cast<double>(std::max<std::int64_t>(1, s.tally.members));
  const double T = m.pooled_s;
  if (T > 0) {
    m.mean_torque_N_m = k.torque_impulse_N_m_s / T;
    m.mean_power_W = k.blade_energy_J / T;
  }
  const auto& t = s.tally;
  for (std::size_t f = 0; f < t.shear_energy_J.size(); ++f) {
    m.shear_energy_J += t.shear_energy_J[f];
    m.slip_energy_J += t.slip_energy_J[f];
    m.normal_impulse_N_s += t.normal_impulse_N_s[f];
    m.contact_steps += t.contact_steps[f];
    m.contacts_started += t.contacts_started[f];
  }
  m.volume_m3 = mesh_volume_m3(s.blade.V_m, s.blade.F);
  m.original_volume_m3 = mesh_volume_m3(s.blade.V_original_m, s.blade.F);
  for (const double d : s.wear.last_depth_m) m.last_max_wear_m = std::max(m.last_max_wear_m, d);
  m.min_quality = min_triangle_quality(s.blade.V_m, s.blade.F);
  {
    const TriangleMesh unworn = build_blade_mesh(m.c.blade_length_m(), m.c.blade.thickness_m, m.c.blade.height_m,
                                                 m.c.blade.floor_clearance_m, m.c.blade.edge_length_m);
    if (unworn.F.rows() == s.blade.F.rows() && unworn.V_m.rows() == s.blade.V_original_m.rows()) {
      for (Eigen::Index f = 0; f < s.blade.F.rows(); ++f)
        m.triangles_reconnected += unworn.F.row(f) != s.blade.F.row(f) ? 1 : 0;
      for (Eigen::Index v = 0; v < s.blade.V_original_m.rows(); ++v)
        m.vertices_relocated += unworn.V_m.row(v) != s.blade.V_original_m.row(v) ? 1 : 0;
    } else {
      m.vertices_collapsed = static_cast<std::int64_t>(unworn.V_m.rows() - s.blade.V_original_m.rows());
      m.triangles_collapsed = static_cast<std::int64_t>(unworn.F.rows() - s.blade.F.rows());
    }
  }
  if (t.blocks_done >= 2) {
    std::vector<double> rse, energy;
    for (std::size_t f = 0; f < t.shear_energy_J.size(); ++f) {
      if (!(t.shear_energy_J[f] > 0.0)) continue;
      const double e = shear_power_relative_error(t, f);
      if (std::isnan(e)) continue;  // energy only in the open block
      rse.push_back(e);
      energy.push_back(t.shear_energy_J[f]);
    }
    m.triangles_touched = static_cast<std::int64_t>(rse.size());
    median_and_share(rse, energy, m.shear_energy_J, m.median_rse, m.energy_share_rse_10);
  }
  if (t.members >= 2) {
    std::vector<double> rse, energy;
    for (std::size_t f = 0; f < t.shear_energy_J.size(); ++f) {
      const double e = shear_power_relative_error_between_members(t, f);
      if (std::isnan(e)) continue;
      rse.push_back(e);
      energy.push_back(t.shear_energy_J[f]);
    }
    median_and_share(rse, energy, m.shear_energy_J, m.median_rse_members, m.energy_share_rse_members_10);
  }
  std::vector<int> order(t.shear_energy_J.size());
  std::iota(order.begin(), order.end(), 0);
  const std::size_t top = std::min<std::size_t>(5, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<long>(top), order.end(), [&](int a, int b) {
    return t.shear_energy_J[a] > t.shear_energy_J[b] || (t.shear_energy_J[a] == t.shear_energy_J[b] && a < b);
  });
  for (std::size_t r = 0; r < top && T > 0; ++r) {
    const int f = order[r];
    if (t.shear_energy_J[f] <= 0) break;
    Hot h;
    h.triangle = f;
    h.centroid_m = (s.blade.V_m.row(s.blade.F(f, 0)) + s.blade.V_m.row(s.blade.F(f, 1)) + s.blade.V_m.row(s.blade.F(f, 2))).transpose() / 3.0;
    const double area = triangle_area_m2(s.blade.V_m, s.blade.F, f);
    h.shear_power_W = t.shear_energy_J[f] / T;
    h.slip_power_W = t.slip_energy_J[f] / T;
    h.pressure_Pa = t.normal_impulse_N_s[f] / T / area;
    h.sliding_speed_m_s = t.contact_time_s[f] > 0 ? t.sliding_distance_m[f] / t.contact_time_s[f] : 0.0;
    h.contact_steps = t.contact_steps[f];
    h.rse_blocks = shear_power_relative_error(t, static_cast<std::size_t>(f));
    h.rse_members = shear_power_relative_error_between_members(t, static_cast<std::size_t>(f));
    m.hottest.push_back(h);
  }
  return m;
}

void print_text(const Summary& m, const State& s) {
  const auto& k = s.clock;
  std::printf("file            %s\n", m.file.c_str());
  std::printf("case            %s\n", m.c.name.c_str());
  std::printf("step            %lld (completed wear windows)\n", static_cast<long long>(k.windows_done));
  std::printf("window          %lld / %lld time steps (%.1f%%), dt %.4g s\n", static_cast<long long>(k.window_steps_done),
              static_cast<long long>(k.window_steps_total), 100.0 * m.window_fraction, k.dt_s);
  std::printf("time            %.6f s simulated, blade angle %.4f rad\n", k.time_s, s.blade.angle_rad);
  std::printf("particles       %lld (%s, %.3g-%.3g mm)%s\n", static_cast<long long>(m.particles),
              m.c.particles.shape.c_str(), m.c.particles.d_min_m * 1e3, m.c.particles.d_max_m * 1e3,
              m.c.bowl.half() ? "; half bowl (bowl.symmetry = half): their mirror images fill the other half, "
                                "torque and tallies count both" : "");
  if (m.c.particles.superquadric()) {
    const auto& P = s.particles;
    double m_lo = INFINITY, m_hi = 0.0, b_lo = INFINITY, b_hi = 0.0, c_lo = INFINITY, c_hi = 0.0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Vec4& sh = P.shape[i];
      m_lo = std::min(m_lo, sh[3]), m_hi = std::max(m_hi, sh[3]);
      b_lo = std::min(b_lo, sh[1] / sh[0]), b_hi = std::max(b_hi, sh[1] / sh[0]);
      c_lo = std::min(c_lo, sh[2] / sh[0]), c_hi = std::max(c_hi, sh[2] / sh[0]);
    }
    std::printf("shapes          super-quadrics, blockiness m %.3g-%.3g, b/a %.3g-%.3g, c/a %.3g-%.3g (diameters: equivalent volume)\n",
                m_lo, m_hi, b_lo, b_hi, c_lo, c_hi);
    const ContactStats& cs = s.contact_stats;
    const double ev = static_cast<double>(std::max<std::int64_t>(1, cs.evaluated));
    std::printf("shape contacts  %lld searched this window (%lld touching): %.3g Newton iterations each,\n"
                "                fallback %.3g%%, failed %.3g%% (stop above %.3g%%), worst residual %.3g\n",
                static_cast<long long>(cs.evaluated), static_cast<long long>(cs.touching),
                static_cast<double>(cs.fast_iterations) / ev, 100.0 * static_cast<double>(cs.fallbacks) / ev,
                100.0 * static_cast<double>(cs.failures) / ev, 100.0 * m.c.superquadric.max_failure_rate,
                cs.worst_residual);
  }
  std::printf("bed height      %.2f mm\n", m.bed_height_m * 1e3);
  std::printf("kinetic energy  %.4g J\n", m.kinetic_energy_J);
  std::printf("largest overlap %.3g um (particle %.3g, floor %.3g, wall %.3g, blade %.3g um)\n",
              m.overlaps.largest_m() * 1e6, m.overlaps.particle_m * 1e6, m.overlaps.floor_m * 1e6,
              m.overlaps.cylinder_m * 1e6, m.overlaps.blade_m * 1e6);
  if (s.tally.members >= 2)
    std::printf("ensemble        the tally, blade energy and torque impulse pool %lld members of %.4g s each (%.4g s)\n",
                static_cast<long long>(s.tally.members), m.window_elapsed_s, m.pooled_s);
  std::printf("blade           mean torque %.4g N m, mean power %.4g W over %.4g s (%zu samples stored)\n",
              m.mean_torque_N_m, m.mean_power_W, m.pooled_s, s.series.time_s.size());
  std::printf("tally           %zu triangles: shear energy %.4g J (%.4g W), slip energy %.4g J, normal impulse %.4g N s,\n"
              "                %lld contact-steps, %lld contacts started\n",
              s.tally.shear_energy_J.size(), m.shear_energy_J,
              m.pooled_s > 0 ? m.shear_energy_J / m.pooled_s : 0.0, m.slip_energy_J,
              m.normal_impulse_N_s, static_cast<long long>(m.contact_steps), static_cast<long long>(m.contacts_started));
  if (!m.hottest.empty()) {
    std::printf("hottest         triangle   centroid x,y,z (mm)        shear W    pressure Pa  slide m/s  contact-steps"
                "  rel. error: blocks  members\n");
    for (const Hot& h : m.hottest) {
      std::printf("                %8d   %7.2f %6.2f %6.2f   %10.4g %12.4g %10.4g %10lld %13.3g %8.3g\n", h.triangle,
                  h.centroid_m.x() * 1e3, h.centroid_m.y() * 1e3, h.centroid_m.z() * 1e3, h.shear_power_W, h.pressure_Pa,
                  h.sliding_speed_m_s, static_cast<long long>(h.contact_steps), h.rse_blocks, h.rse_members);
    }
  }
  std::printf("mesh            %lld triangles, smallest quality %.3f", static_cast<long long>(s.blade.F.rows()),
              m.min_quality);
  if (m.triangles_reconnected > 0 || m.vertices_relocated > 0)
    std::printf("; mesh improvement since step 0: %lld triangles re-connected by edge flips, %lld vertices moved "
                "along the surface", static_cast<long long>(m.triangles_reconnected),
                static_cast<long long>(m.vertices_relocated));
  if (m.vertices_collapsed != 0 || m.triangles_collapsed != 0)
    std::printf("; local remesh since step 0: %lld vertices and %lld triangles removed by edge collapse",
                static_cast<long long>(m.vertices_collapsed), static_cast<long long>(m.triangles_collapsed));
  std::printf("\n");
  const auto& w = s.wear;
  const bool per_area = m.c.wear.law == "per_area";
  const double alpha = per_area ? w.alpha_m3_per_W : w.alpha_m_per_W;
  std::printf("wear            law %s, alpha %.4g %s%s, smoothing %s, %zu erosions, blade volume %.6g mm^3 (%.4g mm^3 "
              "lost since step 0)\n",
              m.c.wear.law.c_str(), alpha, per_area ? "m^3/W" : "m/W",
              w.alpha_calibrated ? " (calibrated)" : alpha > 0 ? " (given)" : " (not set yet)",
              m.c.wear.smoothing_length_m > 0 ? (num(m.c.wear.smoothing_length_m * 1e3) + " mm").c_str() : "off",
              w.window.size(), m.volume_m3 * 1e9, (m.original_volume_m3 - m.volume_m3) * 1e9);
  if (w.alpha_calibrated && w.calibration_relative_error > 0.0)
    std::printf("                calibrated (wear.calibration = %s) on triangle %d, its shear energy known to %.3g "
                "(relative standard error)\n",
                m.c.wear.calibration.c_str(), w.calibration_triangle, w.calibration_relative_error);
  if (!w.window.empty()) {
    const std::size_t e = w.window.size() - 1;
    std::printf("                last erosion: %.4g mm^3 lost against sum W_E A_E %.4g mm^3 (ratio %.4f), %d sub-steps\n",
                w.volume_lost_m3[e] * 1e9, w.expected_loss_m3[e] * 1e9, w.volume_lost_m3[e] / w.expected_loss_m3[e],
                w.substeps[e]);
    std::printf("                largest W_E %.4g mm, deepest node motion %.4g mm\n", m.last_max_wear_m * 1e3,
                w.max_node_motion_m[e] * 1e3);
    std::printf("                deepest cumulative wear %.4g mm at (%.2f, %.2f, %.2f) mm (blade frame)\n",
                w.max_depth_m[e] * 1e3, w.max_depth_at_m[e].x() * 1e3, w.max_depth_at_m[e].y() * 1e3,
                w.max_depth_at_m[e].z() * 1e3);
  }
  if (m.triangles_touched > 0) {
    std::printf("statistics      %lld triangles touched; S_E relative standard error (%lld closed blocks of %lld): "
                "median %.3g,\n"
                "                %.1f%% of the shear energy on triangles known to better than 10%%\n",
                static_cast<long long>(m.triangles_touched), static_cast<long long>(s.tally.blocks_done),
                static_cast<long long>(tally_blocks), m.median_rse, 100.0 * m.energy_share_rse_10);
    if (s.tally.members >= 2)
      std::printf("                between the %lld members (independent samples): median %.3g, %.1f%% of the shear "
                  "energy known to better than 10%%\n",
                  static_cast<long long>(s.tally.members), m.median_rse_members, 100.0 * m.energy_share_rse_members_10);
  }
  const auto& p = s.provenance;
  std::printf("content hash    %s\n", m.content_hash.c_str());
  std::printf("parent          %s\n", p.parent_hash.empty() ? "(none: made by init)" : p.parent_hash.c_str());
  if (!p.lineage.empty()) {
    std::printf("lineage         back to step 0, oldest first (content hash, command):\n");
    std::istringstream in(p.lineage);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) std::printf("                %s\n", line.c_str());
  }
  if (!p.members.empty()) {
    std::printf("members         pooled by erode, first (whose particles carry on) first:\n");
    std::istringstream in(p.members);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) std::printf("                %s\n", line.c_str());
  }
  std::printf("made by         %s\n", p.command.c_str());
  std::printf("                wearstep %s, %d threads, %s wall, %s on %s\n", p.code_version.c_str(), p.threads,
              format_duration(p.wall_time_s).c_str(), p.created_utc.c_str(), p.host.c_str());
}

void print_json(const Summary& m, const State& s) {
  const auto& k = s.clock;
  const auto& p = s.provenance;
  std::ostringstream o;
  o << "{\n";
  o << "  \"schema\": \"wearstep-inspect\",\n  \"schema_version\": 1,\n";
  o << "  \"file\": \"" << json_escape(m.file) << "\",\n";
  o << "  \"case\": \"" << json_escape(m.c.name) << "\",\n";
  o << "  \"step\": " << k.windows_done << ",\n";
  o << "  \"window\": {\"steps_done\": " << k.window_steps_done << ", \"steps_total\": " << k.window_steps_total
    << ", \"fraction\": " << num(m.window_fraction) << ", \"dt_s\": " << num(k.dt_s)
    << ", \"elapsed_s\": " << num(m.window_elapsed_s) << ", \"members\": " << std::max<std::int64_t>(1, s.tally.members)
    << ", \"pooled_s\": " << num(m.pooled_s) << "},\n";
  o << "  \"time_s\": " << num(k.time_s) << ",\n  \"blade_angle_rad\": " << num(s.blade.angle_rad) << ",\n";
  o << "  \"particles\": " << m.particles << ",\n";
  {
    const ContactStats& cs = s.contact_stats;
    const double ev = static_cast<double>(std::max<std::int64_t>(1, cs.evaluated));
    o << "  \"shape\": \"" << json_escape(m.c.particles.shape) << "\",\n";
    o << "  \"symmetry\": \"" << json_escape(m.c.bowl.symmetry) << "\",\n";
    o << "  \"shape_contacts\": {\"evaluated\": " << cs.evaluated << ", \"touching\": " << cs.touching
      << ", \"mean_iterations\": " << num(static_cast<double>(cs.fast_iterations) / ev)
      << ", \"fallbacks\": " << cs.fallbacks << ", \"fallback_rate\": " << num(static_cast<double>(cs.fallbacks) / ev)
      << ", \"failures\": " << cs.failures << ", \"failure_rate\": " << num(static_cast<double>(cs.failures) / ev)
      << ", \"max_failure_rate\": " << num(m.c.superquadric.max_failure_rate)
      << ", \"worst_residual\": " << num(cs.worst_residual) << "},\n";
  }
  o << "  \"bed_height_m\": " << num(m.bed_height_m) << ",\n";
  o << "  \"kinetic_energy_J\": " << num(m.kinetic_energy_J) << ",\n";
  o << "  \"largest_overlap_m\": {\"any\": " << num(m.overlaps.largest_m()) << ", \"particle\": " << num(m.overlaps.particle_m)
    << ", \"floor\": " << num(m.overlaps.floor_m) << ", \"cylinder\": " << num(m.overlaps.cylinder_m)
    << ", \"blade\": " << num(m.overlaps.blade_m) << "},\n";
  o << "  \"blade\": {\"mean_torque_N_m\": " << num(m.mean_torque_N_m) << ", \"mean_power_W\": " << num(m.mean_power_W)
    << ", \"triangles\": " << s.blade.F.rows() << ", \"vertices\": " << s.blade.V_m.rows()
    << ", \"volume_m3\": " << num(mesh_volume_m3(s.blade.V_m, s.blade.F)) << ", \"min_triangle_quality\": "
    << num(m.min_quality) << ", \"triangles_reconnected\": " << m.triangles_reconnected
    << ", \"vertices_relocated\": " << m.vertices_relocated << "},\n";
  o << "  \"tally\": {\"shear_energy_J\": " << num(m.shear_energy_J) << ", \"slip_energy_J\": " << num(m.slip_energy_J)
    << ", \"normal_impulse_N_s\": " << num(m.normal_impulse_N_s) << ", \"contact_steps\": " << m.contact_steps
    << ", \"contacts_started\": " << m.contacts_started << ", \"mean_shear_power_W\": "
    << num(m.pooled_s > 0 ? m.shear_energy_J / m.pooled_s : 0.0) << "},\n";
  const auto& w = s.wear;
  o << "  \"wear\": {\"law\": \"" << m.c.wear.law << "\", \"alpha_m_per_W\": " << num(w.alpha_m_per_W)
    << ", \"alpha_m3_per_W\": " << num(w.alpha_m3_per_W) << ", \"alpha_calibrated\": "
    << (w.alpha_calibrated ? "true" : "false") << ", \"smoothing_length_m\": " << num(m.c.wear.smoothing_length_m)
    << ", \"calibration\": \"" << m.c.wear.calibration << "\", \"calibration_triangle\": "
    << (w.alpha_calibrated ? w.calibration_triangle : -1) << ", \"calibration_relative_error\": "
    << num(w.alpha_calibrated ? w.calibration_relative_error : NAN) << ", \"erosions\": " << w.window.size()
    << ", \"volume_m3\": " << num(m.volume_m3) << ", \"volume_lost_since_start_m3\": "
    << num(m.original_volume_m3 - m.volume_m3);
  if (!w.window.empty()) {
    const std::size_t e = w.window.size() - 1;
    o << ", \"last_volume_lost_m3\": " << num(w.volume_lost_m3[e]) << ", \"last_expected_loss_m3\": "
      << num(w.expected_loss_m3[e]) << ", \"max_depth_m\": " << num(w.max_depth_m[e]) << ", \"max_depth_at_m\": ["
      << num(w.max_depth_at_m[e].x()) << ", " << num(w.max_depth_at_m[e].y()) << ", " << num(w.max_depth_at_m[e].z())
      << "], \"substeps\": " << w.substeps[e] << ", \"last_max_wear_m\": " << num(m.last_max_wear_m)
      << ", \"last_max_node_motion_m\": " << num(w.max_node_motion_m[e]);
  }
  o << "},\n";
  o << "  \"statistics\": {\"closed_blocks\": " << s.tally.blocks_done << ", \"blocks_per_window\": " << tally_blocks
    << ", \"triangles_touched\": " << m.triangles_touched << ", \"median_relative_error\": "
    << num(m.median_rse) << ", \"energy_share_error_below_10pct\": " << num(m.energy_share_rse_10)
    << ", \"members\": " << std::max<std::int64_t>(1, s.tally.members) << ", \"median_relative_error_between_members\": "
    << num(m.median_rse_members) << ", \"energy_share_error_below_10pct_between_members\": "
    << num(m.energy_share_rse_members_10) << "},\n";
  o << "  \"hottest_triangles\": [";
  for (std::size_t i = 0; i < m.hottest.size(); ++i) {
    const Hot& h = m.hottest[i];
    o << (i ? ",\n" : "\n") << "    {\"triangle\": " << h.triangle << ", \"centroid_m\": [" << num(h.centroid_m.x()) << ", "
      << num(h.centroid_m.y()) << ", " << num(h.centroid_m.z()) << "], \"shear_power_W\": " << num(h.shear_power_W)
      << ", \"slip_power_W\": " << num(h.slip_power_W) << ", \"pressure_Pa\": " << num(h.pressure_Pa)
      << ", \"sliding_speed_m_s\": " << num(h.sliding_speed_m_s) << ", \"contact_steps\": " << h.contact_steps
      << ", \"relative_error\": " << num(h.rse_blocks) << ", \"relative_error_between_members\": " << num(h.rse_members)
      << "}";
  }
  o << (m.hottest.empty() ? "],\n" : "\n  ],\n");
  o << "  \"content_hash\": \"" << m.content_hash << "\",\n";
  o << "  \"lineage\": {\"parent_hash\": " << (p.parent_hash.empty() ? std::string("null") : "\"" + p.parent_hash + "\"")
    << ", \"chain\": [";
  {
    std::istringstream in(p.lineage);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const auto space = line.find(' ');
      o << (first ? "" : ", ") << "{\"content_hash\": \"" << line.substr(0, space) << "\", \"command\": \""
        << json_escape(space == std::string::npos ? "" : line.substr(space + 1)) << "\"}";
      first = false;
    }
  }
  o << "], \"members\": [";
  {
    std::istringstream in(p.members);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const auto space = line.find(' ');
      o << (first ? "" : ", ") << "{\"content_hash\": \"" << line.substr(0, space) << "\", \"command\": \""
        << json_escape(space == std::string::npos ? "" : line.substr(space + 1)) << "\"}";
      first = false;
    }
  }
  o << "]},\n";
  o << "  \"provenance\": {\"code_version\": \"" << json_escape(p.code_version) << "\", \"threads\": " << p.threads
    << ", \"wall_time_s\": " << num(p.wall_time_s) << ", \"host\": \"" << json_escape(p.host) << "\", \"created_utc\": \""
    << json_escape(p.created_utc) << "\", \"command\": \"" << json_escape(p.command) << "\"}\n";
  o << "}\n";
  std::fputs(o.str().c_str(), stdout);
}

}  // namespace

int cmd_inspect(const std::vector<std::string>& args) {
  std::string path;
  bool json = false, help = false;
  CommonOptions common;
  po::options_description opts(
      "wearstep inspect FILE.h5 [--json]\n\n"
      "Summarises a checkpoint: case, step, window progress, time, particle count, bed height,\n"
      "kinetic energy, largest overlaps, mean blade torque and power over the window, tally totals,\n"
      "the hottest blade triangles, and where the file came from. --json prints the same as one\n"
      "JSON object (documented in docs/inspect-json.md).\n\nOptions");
  opts.add_options()("help,h", po::bool_switch(&help), "show this help")("json", po::bool_switch(&json),
                                                                          "machine-readable output");
  add_common_options(opts, common);
  if (const auto done = parse_subcommand("inspect", args, opts, path)) return *done;
  if (const auto bad = apply_common_options("inspect", common)) return *bad;
  if (path.empty()) {
    std::fprintf(stderr, "wearstep inspect: need a checkpoint file (see wearstep inspect --help)\n");
    return exit_usage;
  }
  try {
    const State s = read_checkpoint(path);
    const Summary m = summarise(path, s);
    if (json) print_json(m, s);
    else print_text(m, s);
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wearstep inspect: %s\n", e.what());
    return exit_failure;
  }
}

}  // namespace wearstep::cli
