// wearstep fork IN.h5 -o OUT.h5 --set k=v ... [--seed S]: a branch with changed parameters.
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/core/random.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/sim/half_bowl.hpp"
#include "wearstep/sim/time_step.hpp"

namespace po = boost::program_options;

namespace wearstep::cli {

namespace {

// Keys fixed by the state itself: changing them would need a new init.
const std::set<std::string> rebuild_keys = {
    "bowl.diameter_m",       "blade.height_m",         "blade.thickness_m",       "blade.floor_clearance_m",
    "blade.wall_clearance_m", "blade.edge_length_m",   "blade.initial_angle_rad", "particles.shape",
    "particles.count",       "particles.d_min_m",      "particles.d_max_m",       "particles.density_kg_m3",
    "particles.blockiness_min", "particles.blockiness_max", "particles.aspect_b_min", "particles.aspect_b_max",
    "particles.aspect_c_min", "particles.aspect_c_max",
    "init.seed",             "time.settle_s",          "time.proxy_settle_s",          "time.warmup_revolutions"};
// Keys that fix the current window's time steps: they may change only between windows.
const std::set<std::string> window_keys = {"blade.rpm", "time.steps_per_collision", "time.dt_s",
                                           "time.window_revolutions"};

std::string key_of(const std::string& assignment) { return assignment.substr(0, assignment.find('=')); }

}  // namespace

int cmd_fork(const std::vector<std::string>& args) {
  std::string in_path, out_path;
  std::vector<std::string> sets;
  long long seed = -1;
  CommonOptions common;
  bool force = false, help = false, seed_given = false;
  po::options_description opts(
      "wearstep fork IN.h5 -o OUT.h5 --set section.key=value ... [--seed S]\n\n"
      "Starts a branch of a run from IN.h5 with changed parameters (friction, restitution, rpm,\n"
      "window length, wear coefficient or target, ...). `wearstep step` continues it. Keys that\n"
      "the state was built with (particle count and sizes, bowl and blade geometry, init keys)\n"
      "are refused: they need a new init. Time-step keys (blade.rpm, time.*) change only at a\n"
      "window boundary. --seed S perturbs every particle velocity by a reproducible random\n"
      "amount of 1e-6 of the blade tip speed, for ensembles that measure the spread of the\n"
      "prediction. A fork with no change and no seed is the same state bit for bit. The new\n"
      "file records its parent; `wearstep inspect` prints the chain back to step 0.\n\n"
      "--set bowl.symmetry=half (at a window boundary) turns a full bowl into its half y >= 0\n"
      "with a periodic seam: the particles of y < 0 go (their mirrors stand for them); the few\n"
      "at the seam that a mirror would overlap more than the bed's deepest overlap move to\n"
      "above the bed and fall back in; contacts across the seam start without history. A half\n"
      "bowl cannot be forked back to a full one.\n\nOptions");
  opts.add_options()("help,h", po::bool_switch(&help), "show this help")(
      "output,o", po::value(&out_path), "checkpoint to write")(
      "set", po::value(&sets)->composing(), "change a case key: --set section.key=value (repeatable)")(
      "seed", po::value(&seed)->notifier([&](long long) { seed_given = true; }),
      "perturb particle velocities reproducibly with this seed (>= 0)")(
      "force", po::bool_switch(&force), "overwrite OUT.h5 if it exists");
  add_common_options(opts, common);
  if (const auto done = parse_subcommand("fork", args, opts, in_path)) return *done;
  if (const auto bad = apply_common_options("fork", common)) return *bad;
  if (in_path.empty() || out_path.empty()) {
    std::fprintf(stderr, "wearstep fork: need an input checkpoint and -o OUT.h5 (see wearstep fork --help)\n");
    return exit_usage;
  }
  if (seed_given && seed < 0) {
    std::fprintf(stderr, "wearstep fork: --seed %lld: a seed must be 0 or more (see wearstep fork --help)\n", seed);
    return exit_usage;
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    if (!force && std::filesystem::exists(out_path)) throw Error(out_path + " exists; use --force to overwrite");
    State s = read_checkpoint(in_path);
    const std::string parent = state_content_hash(s);
    const Case before = parse_case_text(s.case_text, in_path + " (/case)");
    const bool mid_window = s.clock.window_steps_done > 0 && s.clock.window_steps_done < s.clock.window_steps_total;
    for (const auto& a : sets) {
      const std::string key = key_of(a);
      if (rebuild_keys.count(key)) {
        throw Error("--set " + a + ": " + key + " is part of how the state was built (particles, bowl, blade mesh or "
                    "init); it cannot change mid-life: start a new run with wearstep init");
      }
      if (mid_window && window_keys.count(key)) {
        throw Error("--set " + a + ": " + key + " fixes the time steps of the window in progress (" +
                    std::to_string(100.0 * s.clock.window_steps_done / s.clock.window_steps_total) +
                    "% done); fork from a checkpoint at the end of a window");
      }
    }
    const Case after = parse_case_text(s.case_text, in_path + " (/case)", sets);
    derive_time_step(after);  // refuses an unstable time step now, not at the next step
    std::string conversion;
    if (before.bowl.half() && !after.bowl.half())
      throw Error("--set bowl.symmetry=" + after.bowl.symmetry + ": " + in_path +
                  " is a half bowl; its other half was never simulated: start a full run with wearstep init");
    if (!before.bowl.half() && after.bowl.half()) {
      if (mid_window)
        throw Error("--set bowl.symmetry=half: the window in progress (" +
                    std::to_string(100.0 * s.clock.window_steps_done / s.clock.window_steps_total) +
                    "% done) tallies the whole blade; fork from a checkpoint at the end of a window");
      const HalfBowlReport r = convert_to_half_bowl(s, 0.5 * after.bowl.diameter_m, after.particles.superquadric());
      conversion = "; half bowl: " + std::to_string(r.kept) + " particles kept, " + std::to_string(r.dropped_other_half) +
                   " of y < 0 dropped, " + std::to_string(r.moved_overlap) +
                   " moved from the seam to above the bed (a mirror overlapped them)";
    }
    if (!sets.empty()) {
      // The wear coefficient lives in the state once set: a new one given here replaces it; a new
      // calibration target is meaningless once alpha is calibrated.
      // Each law keeps its own coefficient (wear.alpha_m_per_W, wear.alpha_m3_per_W).
      const bool per_area = after.wear.law == "per_area";
      const double state_alpha = per_area ? s.wear.alpha_m3_per_W : s.wear.alpha_m_per_W;
      if (after.wear.alpha_m_per_W != before.wear.alpha_m_per_W) {
        s.wear.alpha_m_per_W = after.wear.alpha_m_per_W;
        s.wear.alpha_calibrated = 0;
      } else if (after.wear.alpha_m3_per_W != before.wear.alpha_m3_per_W) {
        s.wear.alpha_m3_per_W = after.wear.alpha_m3_per_W;
        s.wear.alpha_calibrated = 0;
      } else if (after.wear.target_depth_m != before.wear.target_depth_m && state_alpha > 0.0) {
        throw Error("wear.target_depth_m only calibrates alpha on the first window, and alpha is already " +
                    num(state_alpha) + (per_area ? " m^3/W; change wear.alpha_m3_per_W" : " m/W; change wear.alpha_m_per_W") +
                    " instead");
      }
      s.case_text = case_to_ini(after);
    }
    if (seed >= 0) {
      SplitMix64 rng{static_cast<std::uint64_t>(seed)};
      const double scale = 1e-6 * after.blade_omega_rad_s() * 0.5 * after.blade_length_m();
      for (auto& v : s.particles.v_m_s)
        v += scale * Vec3(2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string lineage = s.provenance.lineage + parent + " " + s.provenance.command + "\n";
    // The window in progress, or just flowed and waiting for erode, is still the one that started
    // from the same checkpoint: a fork of a flow member (say with another wear setting) pools
    // with the other members of its window.
    const std::string start_key = s.provenance.window_start_key;
    s.provenance = make_provenance(join_command("fork", args), wall, parent);
    s.provenance.lineage = lineage;
    s.provenance.window_start_key = start_key;
    if (const auto dir = std::filesystem::path(out_path).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
    write_checkpoint(out_path, s, force);
    std::printf("wrote %s: fork of %s (%zu change%s%s%s)\n", out_path.c_str(), in_path.c_str(), sets.size(),
                sets.size() == 1 ? "" : "s", seed >= 0 ? (", seed " + std::to_string(seed)).c_str() : "",
                conversion.c_str());
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wearstep fork: %s\n", e.what());
    return exit_failure;
  }
}

}  // namespace wearstep::cli
