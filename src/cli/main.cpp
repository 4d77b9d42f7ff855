// wearstep: DEM wear prediction for mixer blades. This file only dispatches subcommands.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"

namespace {

const char* usage =
    "wearstep " WEARSTEP_VERSION " - predicts how a mixer blade wears under the particles it drives.\n"
    "\n"
    "A run is a chain of HDF5 checkpoints, one per wear window (two blade revolutions by default):\n"
    "  wearstep init CASE.ini -o checkpoints/run/step-000.h5     place, settle and warm up the particles\n"
    "  wearstep step IN.h5 -o OUT.h5                             simulate one window, tally, erode the blade\n"
    "  wearstep run IN.h5 --steps 8 --dir DIR                    a lifespan: eight steps, one checkpoint each\n"
    "  wearstep flow IN.h5 -o MEMBER.h5                          a window and its tally, not eroded (ensembles)\n"
    "  wearstep erode MEMBER.h5 [MEMBER2.h5 ...] -o OUT.h5       pool members' tallies, erode the blade\n"
    "  wearstep inspect FILE.h5 [--json]                         summarise a checkpoint\n"
    "  wearstep fork IN.h5 -o OUT.h5 --set k=v [--seed S]        branch a run with changed parameters\n"
    "  wearstep diff A.h5 B.h5 [--json] [--tol X]                what differs between two checkpoints\n"
    "  wearstep export DIR_OR_FILE... -o DIR [--format F]       checkpoints for ParaView, VTK, meshio\n"
    "\n"
    "Each subcommand has its own --help. Cases live in cases/*.ini; every key is documented there\n"
    "and can be overridden with --set section.key=value.\n"
    "\n"
    "Options: --help, --version\n"
    "\n"
    "Every subcommand takes --threads N (default: all cores) and --quiet (no progress output).\n"
    "Waiting threads sleep (OMP_WAIT_POLICY=passive) unless OMP_WAIT_POLICY is set: spinning\n"
    "threads slow a run by orders of magnitude on a machine that has other work.\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace wearstep::cli;
  // OpenMP threads that spin while they wait take the core from the thread they wait for
  // whenever the machine has other work, which makes a run next to one other busy process many
  // times slower with libgomp's default than with passive waiting (docs/decisions.md). libgomp reads
  // the policy when it loads, so set it and start again, unless the user chose one.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: then run with the default
  }
  if (argc < 2) {
    std::fputs(usage, stderr);
    return exit_usage;
  }
  const std::string sub = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  if (sub == "--help" || sub == "-h" || sub == "help") {
    std::fputs(usage, stdout);
    return exit_ok;
  }
  if (sub == "--version") {
    std::printf("wearstep %s\n", WEARSTEP_VERSION);
    return exit_ok;
  }
  if (sub == "init") return cmd_init(args);
  if (sub == "step") return cmd_step(args);
  if (sub == "inspect") return cmd_inspect(args);
  if (sub == "run") return cmd_run(args);
  if (sub == "fork") return cmd_fork(args);
  if (sub == "diff") return cmd_diff(args);
  if (sub == "export") return cmd_export(args);
  if (sub == "flow") return cmd_flow(args);
  if (sub == "erode") return cmd_erode(args);
  std::fprintf(stderr, "wearstep: unknown subcommand '%s' (expected init, step, flow, erode, run, inspect, fork, diff or export; see wearstep --help)\n",
               sub.c_str());
  return exit_usage;
}
