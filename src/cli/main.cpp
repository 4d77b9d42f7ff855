// wearstep: DEM wear prediction for mixer blades. This file only dispatches subcommands.
#include <cstdio>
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
    "  wearstep step IN.h5 -o OUT.h5                             simulate one window, tally blade wear power\n"
    "  wearstep inspect FILE.h5 [--json]                         summarise a checkpoint\n"
    "\n"
    "Each subcommand has its own --help. Cases live in cases/*.ini; every key is documented there\n"
    "and can be overridden with --set section.key=value.\n"
    "\n"
    "Options: --help, --version\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace wearstep::cli;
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
  std::fprintf(stderr, "wearstep: unknown subcommand '%s' (expected init, step or inspect; see wearstep --help)\n",
               sub.c_str());
  return exit_usage;
}
