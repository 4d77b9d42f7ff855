#include "wearstep/sim/window.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wearstep/core/error.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/sim/time_step.hpp"

namespace wearstep {

namespace {

void start_new_window(const TimeStepInfo& ts, State& s) {
  RunClock& k = s.clock;
  k.dt_s = ts.dt_s;
  k.window_steps_total = ts.window_steps;
  k.window_steps_done = 0;
  k.window_start_time_s = k.time_s;
  k.window_start_angle_rad = s.blade.angle_rad;
  k.blade_energy_J = 0.0;
  k.torque_impulse_N_m_s = 0.0;
  s.tally.resize(static_cast<std::size_t>(s.blade.F.rows()));
  s.series = BladeSeries{};
  s.contact_stats = ContactStats{};
}


}  // namespace

void check_failure_rate(const Case& c, const ContactStats& st, bool final) {
  if (st.evaluated == 0 || (!final && st.evaluated < 1000)) return;
  const double rate = static_cast<double>(st.failures) / static_cast<double>(st.evaluated);
  if (!(rate > c.superquadric.max_failure_rate)) return;
  std::ostringstream msg;
  msg.precision(3);
  msg << "super-quadric contact detection failed in " << st.failures << " of " << st.evaluated
      << " searches (rate " << rate << " > superquadric.max_failure_rate = " << c.superquadric.max_failure_rate
      << "; fallback ran in " << st.fallbacks << ", worst residual " << st.worst_residual
      << "): the step stops without writing a checkpoint; raise superquadric.max_iterations or "
      << "superquadric.fallback_max_iterations, loosen superquadric.tolerance, or use less extreme shapes";
  throw Error(msg.str());
}

namespace {

// Ends a block of the window: its energies go into the sum of squares.
void close_tally_block(Tally& t) {
  for (std::size_t f = 0; f < t.shear_block_J.size(); ++f) {
    t.shear_block_sq_J2[f] += t.shear_block_J[f] * t.shear_block_J[f];
    t.shear_block_J[f] = 0.0;
  }
  ++t.blocks_done;
}

}  // namespace

double shear_power_relative_error(const Tally& t, std::size_t f) {
  const double n = static_cast<double>(t.blocks_done);
  // Closed blocks only: on a mid-window checkpoint the open block's energy is in the total but
  // not yet in the sum of squares.
  const double closed_J = t.shear_energy_J[f] - t.shear_block_J[f];
  if (n < 2 || !(closed_J > 0.0)) return std::nan("");
  const double mean = closed_J / n;
  const double var = std::max(0.0, (t.shear_block_sq_J2[f] / n - mean * mean) * n / (n - 1.0));
  return std::sqrt(var / n) / mean;
}

WindowResult run_window(const Case& c, State& s, const WindowOptions& options) {
  return run_window(c, derive_time_step(c), s, options);
}

namespace {

// The time step this call stops after: fraction --until of the window, or max_steps more.
std::int64_t last_time_step(const RunClock& k, const WindowOptions& options) {
  const std::int64_t total = k.window_steps_total;
  auto target = static_cast<std::int64_t>(std::llround(options.until_fraction * static_cast<double>(total)));
  if (options.max_steps > 0) target = std::min(target, k.window_steps_done + options.max_steps);
  if (target <= k.window_steps_done) {
    throw Error("the window is already " + std::to_string(100.0 * k.window_steps_done / total) +
                "% done, past --until " + std::to_string(options.until_fraction));
  }
  return target;
}

// After time step `done` of the window: the clock, the blade's torque impulse and energy, the
// tally's blocks and the torque series. Time from integer step counts: no drift, and a split
// run lands on the same bits.
void record_time_step(State& s, std::int64_t done, double torque_N_m, double omega_rad_s, std::int64_t sample_every) {
  RunClock& k = s.clock;
  const std::int64_t total = k.window_steps_total;
  k.window_steps_done = done;
  k.time_s = k.window_start_time_s + k.dt_s * static_cast<double>(done);
  k.torque_impulse_N_m_s += torque_N_m * k.dt_s;
  k.blade_energy_J += -torque_N_m * omega_rad_s * k.dt_s;
  if (done * tally_blocks / total != (done - 1) * tally_blocks / total) close_tally_block(s.tally);
  if (done % sample_every == 0) {
    s.series.time_s.push_back(k.time_s);
    s.series.torque_N_m.push_back(torque_N_m);
    s.series.power_W.push_back(-torque_N_m * omega_rad_s);
  }
}

// Overlaps that approach the clearance let particles squeeze into the gap under the blade or
// beside its tips: the springs are too soft for this speed.
void warn_on_overlaps(const Case& c, const EngineCounters& counters, std::vector<std::string>& warnings) {
  const double clearance = std::min(c.blade.floor_clearance_m, c.blade.wall_clearance_m);
  const double worst = std::max(counters.max_overlap_blade_m, counters.max_overlap_wall_m);
  if (!(worst > 0.5 * clearance)) return;
  std::ostringstream w;
  w.precision(3);
  w << "largest particle-wall/blade overlap in this window was " << worst * 1e6 << " um, " << worst / clearance
    << " of the smallest clearance (" << clearance * 1e6 << " um): particles may squeeze into the gap; stiffer "
    << "springs (contact.k_n_N_per_m) would keep them out";
  warnings.push_back(w.str());
}

}  // namespace

WindowResult run_window(const Case& c, const TimeStepInfo& ts, State& s, const WindowOptions& options) {
  if (!(options.until_fraction > 0.0 && options.until_fraction <= 1.0)) {
    throw Error("--until must be in (0, 1], got " + std::to_string(options.until_fraction));
  }
  RunClock& k = s.clock;
  if (k.window_steps_done >= k.window_steps_total) start_new_window(ts, s);
  const std::int64_t total = k.window_steps_total, first = k.window_steps_done;
  const std::int64_t target = last_time_step(k, options);
  const Scene scene = make_scene(c, s, k.dt_s);
  Engine engine(scene, s);
  const double omega = scene.blade_omega_rad_s;
  const std::int64_t sample_every = std::max<std::int64_t>(1, total / blade_series_samples);
  const auto report = [&](std::int64_t done) {
    if (options.progress)
      options.progress(Progress{"window", done - first, target - first,
                                static_cast<double>(done) / static_cast<double>(total),
                                static_cast<std::int64_t>(s.particles.size())});
  };
  WindowResult result;
  const auto loop_start = std::chrono::steady_clock::now();
  report(first);  // no steps done yet: starts the progress clock (rate and ETA count from here)
  for (std::int64_t done = first + 1; done <= target; ++done) {
    // Only the last step publishes the particle state: nothing reads it before the loop ends.
    engine.time_step(blade_angle_after_rad(k.window_start_angle_rad, omega, k.dt_s, done), done == target);
    record_time_step(s, done, engine.last_blade_torque_N_m(), omega, sample_every);
    ++result.steps;
    if (scene.superquadric && result.steps % 500 == 0) {
      ContactStats so_far = s.contact_stats;
      so_far.merge(engine.counters().shape);
      check_failure_rate(c, so_far, false);
    }
    if (result.steps % options.progress_every == 0 || done == target) report(done);
  }
  result.loop_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  engine.store_histories();
  result.window_complete = k.window_steps_done == total;
  if (result.window_complete) ++k.windows_done;
  result.counters = engine.counters();
  s.contact_stats.merge(result.counters.shape);
  if (scene.superquadric) check_failure_rate(c, s.contact_stats, true);
  warn_on_overlaps(c, result.counters, result.warnings);
  return result;
}

}  // namespace wearstep
