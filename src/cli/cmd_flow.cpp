// wearstep flow IN.h5 -o MEMBER.h5: one wear window and its tally, without the erosion.
#include "cli.hpp"

namespace wearstep::cli {

int cmd_flow(const std::vector<std::string>& args) {
  return window_subcommand(
      "flow", args, false,
      "wearstep flow IN.h5 -o MEMBER.h5 [options]\n\n"
      "Runs the window of IN.h5 and its tally as `step` does, but leaves the blade as it is:\n"
      "MEMBER.h5 ends the window with the tally that `wearstep erode` turns into wear. With one\n"
      "member, flow then erode writes the same bits as step. An ensemble samples one window\n"
      "several times, side by side on several cores or machines, and pools the samples before the\n"
      "erosion, for a wear step with less noise:\n\n"
      "  wearstep fork step-003.h5 -o m1-start.h5 --seed 1 [--set time.window_revolutions=0.5]\n"
      "  wearstep fork step-003.h5 -o m2-start.h5 --seed 2 [--set time.window_revolutions=0.5]\n"
      "  wearstep flow m1-start.h5 -o m1.h5        (one job each, any machine)\n"
      "  wearstep flow m2-start.h5 -o m2.h5\n"
      "  wearstep erode m1.h5 m2.h5 -o step-004.h5\n\n"
      "MEMBER.h5 records the checkpoint its window started from (blind to the seed's velocities\n"
      "and the window length), which erode compares. `step` refuses a member (it would skip the\n"
      "erosion). --until splits a flow as it splits a step: the same bits.\n\nOptions");
}

}  // namespace wearstep::cli
