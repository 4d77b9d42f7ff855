// wearstep step IN.h5 -o OUT.h5: one wear window (or the part of it up to --until), then the
// erosion; also the shared body of `step` and `flow` (which leaves the erosion to `erode`).
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/sim/time_step.hpp"
#include "wearstep/run/advance.hpp"
#include "wearstep/sim/window.hpp"

namespace po = boost::program_options;

namespace wearstep::cli {

int cmd_step(const std::vector<std::string>& args) {
  return window_subcommand(
      "step", args, true,
      "wearstep step IN.h5 -o OUT.h5 [options]\n\n"
      "Continues the run in IN.h5 to the end of its wear window (time.window_revolutions blade\n"
      "revolutions), tallying on every blade triangle the shear energy sum |F_t . v_t| dt, slip\n"
      "dissipation, normal impulse, sliding distance and contact counts. When the window is\n"
      "complete the tally becomes wear (W_E = alpha S_E; alpha calibrated on the first window\n"
      "unless wear.alpha_m_per_W is given), the blade mesh is moved inward keeping sharp edges\n"
      "sharp, checked (closed, manifold, outward, no self-intersection, mass balance), and OUT.h5\n"
      "is written; a mesh that fails is written to OUT.h5.rejected.obj instead and step exits 1.\n"
      "If IN.h5 ends a window, a new window starts. IN.h5 is never modified; OUT.h5 appears only\n"
      "when complete. The same input gives the same bits for any --threads and any split\n"
      "into --until parts. `step` is `flow` then `erode` in one go (wearstep flow --help).\n\nOptions");
}

int window_subcommand(const char* name, const std::vector<std::string>& args, bool erode, const char* help_text) {
  std::string in_path, out_path;
  double until = 1.0;
  long long max_steps = 0;
  CommonOptions common;
  bool force = false, help = false;
  po::options_description opts(help_text);
  opts.add_options()("help,h", po::bool_switch(&help), "show this help")(
      "output,o", po::value(&out_path), "checkpoint to write")(
      "until", po::value(&until),
      "stop when this fraction (0 < F < 1) of the window, counted from its start, is done, and write a "
      "mid-window checkpoint that a later step or flow continues")(
      "max-steps", po::value(&max_steps), "also stop after this many time steps (for benchmarks)")(
      "force", po::bool_switch(&force), "overwrite OUT.h5 if it exists");
  add_common_options(opts, common);
  if (const auto done = parse_subcommand(name, args, opts, in_path)) return *done;
  if (const auto bad = apply_common_options(name, common)) return *bad;
  if (in_path.empty() || out_path.empty()) {
    std::fprintf(stderr, "wearstep %s: need an input checkpoint and -o OUT.h5 (see wearstep %s --help)\n", name, name);
    return exit_usage;
  }
  if (!(until > 0.0 && until <= 1.0)) {
    std::fprintf(stderr, "wearstep %s: --until must be in (0, 1], got %g\n", name, until);
    return exit_usage;
  }
  try {
    if (!force && std::filesystem::exists(out_path)) throw Error(out_path + " exists; use --force to overwrite");
    if (std::filesystem::exists(out_path) && std::filesystem::equivalent(in_path, out_path)) {
      throw Error("output " + out_path + " is the input checkpoint; write to a new file");
    }
    State s = read_checkpoint(in_path);
    const Case c = parse_case_text(s.case_text, in_path + " (/case)");
    const TimeStepInfo ts = derive_time_step(c);  // once per invocation, passed down
    for (const auto& w : ts.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (erosion_pending(s))
      throw Error(in_path + ": its window " + std::to_string(s.clock.windows_done) +
                  " is complete but not eroded (a flow member): wearstep erode " + in_path +
                  " [the other members of its window] -o NEXT.h5");
    StepRequest req;
    req.out_path = out_path;
    req.until = until;
    req.max_steps = max_steps;
    req.force = force;
    req.quiet = common.quiet;
    req.erode = erode;
    req.command = join_command(name, args);
    advance_and_write(c, ts, s, req);
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wearstep %s: %s\n", name, e.what());
    return exit_failure;
  }
}

}  // namespace wearstep::cli
