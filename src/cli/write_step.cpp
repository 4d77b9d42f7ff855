// The part of `step`, `run` and `flow` that advances a state by one window (or part of one),
// erodes the blade (not for flow), and writes the next checkpoint, with what the user should see
// of it; and the report of an erosion, which `erode` prints too.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/mesh_file.hpp"
#include "wearstep/sim/time_step.hpp"
#include "wearstep/run/advance.hpp"

namespace wearstep::cli {

void print_erosion(const WearReport& x, const BladeCrossing& b) {
  std::printf("  wear: alpha %.4g %s%s, largest W_E %.4g mm, deepest node motion %.4g mm, volume lost %.4g mm^3 "
              "(sum W_E A_E %.4g mm^3, ratio %.4f), %d sub-steps, min quality %.3f\n",
              x.alpha, x.per_area ? "m^3/W (per area)" : "m/W", x.calibrated_now ? " (calibrated now)" : "",
              x.max_wear_m * 1e3, x.max_node_motion_m * 1e3, x.balance.volume_lost_m3 * 1e9, x.balance.expected_m3 * 1e9,
              x.balance.ratio, x.erosion.substeps, x.erosion.min_quality);
  if (x.calibrated_now)
    std::printf("  calibrated on triangle %d (%d triangle%s averaged), its shear energy known to %.3g (relative "
                "standard error, window blocks)\n",
                x.calibration_triangle, x.calibration_disc_triangles, x.calibration_disc_triangles == 1 ? "" : "s",
                x.calibration_relative_error);
  if (x.remesh.ran)
    std::printf("  local remesh (the erosion could not move a triangle): %d edge collapses in %d attempt%s, %d vertices "
                "and %d triangles removed, volume change %.3g mm^3, min quality %.3f before the erosion\n",
                x.remesh.collapses, x.remesh.attempts, x.remesh.attempts == 1 ? "" : "s", x.remesh.vertices_removed,
                x.remesh.triangles_removed, x.remesh.volume_change_m3 * 1e9, x.remesh.min_quality_after);
  if (x.improve_ran) {
    const MeshImproveReport& m = x.improve;
    std::printf("  mesh improvement (min quality %.3f below wear.min_triangle_quality): %d flips, %d vertices moved, min "
                "quality %.3f -> %.3f, volume change %.3g mm^3, largest vertex depth change %.3g mm, %.3g s; %s\n",
                x.erosion.min_quality, m.flips, m.vertices_moved, m.min_quality_before, m.min_quality_after,
                m.volume_change_m3 * 1e9, m.max_depth_change_m * 1e3, x.improve_wall_s,
                x.improve_accepted ? "kept"
                : x.improve_refusal.empty() ? "nothing to change"
                                            : ("not kept: " + x.improve_refusal).c_str());
  }
  std::printf("  deepest cumulative wear %.4g mm at (%.2f, %.2f, %.2f) mm; mesh valid, volume %.6g mm^3\n",
              x.max_vertex_depth_m * 1e3, x.max_vertex_depth_at_m.x() * 1e3, x.max_vertex_depth_at_m.y() * 1e3,
              x.max_vertex_depth_at_m.z() * 1e3, x.check.volume_m3 * 1e9);
  std::printf("  thinnest blade %.4g mm; the fastest particle reaches %.3g mm into it, %.2g of the %.3g mm that "
              "would take it through\n",
              b.thickness_m * 1e3, b.reach_m * 1e3, b.reach_m / b.limit_m, b.limit_m * 1e3);
  if (b.reach_m > b.limit_m)
    std::fprintf(stderr, "wearstep: warning: a fast particle could be pushed through the blade: "
                         "the next step will refuse to start (stiffer springs or a smaller time step)\n");
}

void advance_and_write(const Case& c, const TimeStepInfo& ts, State& s, const StepRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string parent = state_content_hash(s);
  const std::string lineage = s.provenance.lineage + parent + " " + s.provenance.command + "\n";
  // The window in progress keeps the key of the checkpoint it started from; a new one starts here.
  const std::string start_key =
      s.clock.window_steps_done >= s.clock.window_steps_total ? window_start_key(s) : s.provenance.window_start_key;
  ProgressPrinter printer(req.quiet);
  WindowOptions opt;
  opt.until_fraction = req.until;
  opt.max_steps = req.max_steps;
  opt.progress = std::ref(printer);
  AdvanceResult r;
  try {
    if (req.erode) r = advance(c, ts, s, opt);
    else r.window = flow_window(c, ts, s, opt);
  } catch (const MeshRejected& e) {
    printer.finish();
    const std::string rejected = req.out_path + ".rejected.obj";
    write_obj_mm(rejected, e.V_m, e.F);
    throw Error(std::string(e.what()) + "; no checkpoint written, the rejected mesh is in " + rejected);
  }
  printer.finish();
  for (const auto& w : r.window.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.provenance = make_provenance(req.command, wall, parent);
  s.provenance.lineage = lineage;
  s.provenance.window_start_key = start_key;
  if (const auto dir = std::filesystem::path(req.out_path).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  const auto w0 = std::chrono::steady_clock::now();
  write_checkpoint(req.out_path, s, req.force);
  const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();

  const double elapsed = s.clock.dt_s * static_cast<double>(s.clock.window_steps_done);
  const WindowResult& w = r.window;
  const double contacts = static_cast<double>(w.counters.pair_contacts + w.counters.wall_contacts);
  const double particle_steps = static_cast<double>(w.steps) * static_cast<double>(s.particles.size());
  std::printf("wrote %s: step %lld, window %.1f%% done, %lld time steps in %s%s\n", req.out_path.c_str(),
              static_cast<long long>(s.clock.windows_done),
              100.0 * static_cast<double>(s.clock.window_steps_done) / static_cast<double>(s.clock.window_steps_total),
              static_cast<long long>(w.steps), format_duration(wall).c_str(),
              erosion_pending(s) ? " (not eroded: wearstep erode it, with the other members of its window)" : "");
  if (!req.brief) {
    std::printf("  %.3f M particle-steps/s, %.3f M contacts/s (%.3g contacts per particle-step), %lld neighbour rebuilds\n",
                particle_steps / w.loop_wall_s * 1e-6, contacts / w.loop_wall_s * 1e-6, contacts / particle_steps,
                static_cast<long long>(w.counters.neighbour_rebuilds));
    std::printf("  mean blade torque %.4g N m, mean blade power %.4g W, peak memory %.1f MiB\n",
                elapsed > 0 ? s.clock.torque_impulse_N_m_s / elapsed : 0.0,
                elapsed > 0 ? s.clock.blade_energy_J / elapsed : 0.0, peak_memory_mib());
    print_checkpoint_size(req.out_path, s.particles.size(), write_s);
    if (s.contact_stats.evaluated > 0) {
      const ContactStats& cs = s.contact_stats;
      const double ev = static_cast<double>(cs.evaluated);
      std::printf("  super-quadric contacts: %lld searched, %.3g Newton iterations each, fallback %.3g%%, failed %.3g%%, "
                  "worst residual %.3g\n",
                  static_cast<long long>(cs.evaluated), static_cast<double>(cs.fast_iterations) / ev,
                  100.0 * static_cast<double>(cs.fallbacks) / ev, 100.0 * static_cast<double>(cs.failures) / ev,
                  cs.worst_residual);
    }
  }
  if (r.wear) print_erosion(*r.wear, r.crossing_next);
}

}  // namespace wearstep::cli
