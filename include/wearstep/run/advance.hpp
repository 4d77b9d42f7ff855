#pragma once
// One unit of work of a wear run, above the simulation (sim/) and the wear (wear/): check that
// the blade is thick enough for the particles, simulate the rest of the window, and when the
// window is complete erode the blade (wear/blade_wear.hpp). The state is changed only when
// every check passed.
#include <cmath>
#include <optional>
#include <string>

#include "wearstep/sim/case.hpp"
#include "wearstep/sim/time_step.hpp"
#include "wearstep/sim/window.hpp"
#include "wearstep/state/state.hpp"
#include "wearstep/wear/blade_wear.hpp"

namespace wearstep {

// Can a particle pass through the (worn) blade in one contact? How deep the fastest particle of
// the scene (twice the tip speed plus a fall through the bowl) reaches into the blade: one time
// step of travel plus the spring's peak overlap v sqrt(m_min / k_n), against the smallest
// particle radius: the blade contact's distance is unsigned, so once the centre reaches the
// surface the contact pushes it on through, whatever the thickness (docs/physics.md section
// 10). The thinnest part of the blade (min_mesh_thickness) is reported with it.
struct BladeCrossing {
  double thickness_m = INFINITY;
  Vec3 at_m = Vec3::Zero();
  double speed_m_s = 0.0;
  double reach_m = 0.0;
  double limit_m = INFINITY;  // r_min, the smallest radius or half-extent
};
struct AdvanceResult {
  WindowResult window;
  std::optional<WearReport> wear;    // set when the window completed and the blade was eroded
  // The worn blade against the next window's particles (check_blade_crossing refuses a step
  // whose reach exceeds the limit); set with wear.
  BladeCrossing crossing_next;
};

// `ts`: the case's time step (derive_time_step), the dt of a window not yet started.
BladeCrossing blade_crossing(const Case& c, const TimeStepInfo& ts, const State& s);
BladeCrossing blade_crossing(const Case& c, const State& s);  // derives ts itself
// Throws (naming thickness, place, speed and reach) when the reach exceeds the limit (the speed
// is already the worst the scene can produce).
void check_blade_crossing(const Case& c, const TimeStepInfo& ts, const State& s);

// Whether the state's window is complete but its blade not yet eroded: what `wearstep flow`
// writes, an ensemble member waiting for `wearstep erode`. Every erosion appends the window
// index to the wear history (WearState::window), so such a state is one whose last completed
// window is not the last one eroded.
bool erosion_pending(const State& s);

// The window alone, without erosion (wearstep flow): the blade check (check_blade_crossing),
// then run_window. Refuses (Error) a state whose erosion is pending.
WindowResult flow_window(const Case& c, const TimeStepInfo& ts, State& s, const WindowOptions& options);

// The erosion of a state whose window is complete (erosion_pending), with what the worn blade
// means for the next window. Throws as erode_blade does; WornThroughError names the place.
struct ErodeResult {
  WearReport wear;
  BladeCrossing crossing_next;
};
ErodeResult erode_window(const Case& c, const TimeStepInfo& ts, State& s);

// Runs the window (flow_window) and, when it completes, erodes the blade (erode_window). Throws
// WornThroughError (nothing changed in the blade), MeshRejected, or Error. `ts` is the case's
// time step, derived once by the caller.
AdvanceResult advance(const Case& c, const TimeStepInfo& ts, State& s, const WindowOptions& options);

}  // namespace wearstep
