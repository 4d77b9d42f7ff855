#include "wearstep/run/advance.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wearstep/core/error.hpp"
#include "wearstep/core/format.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/sim/time_step.hpp"

namespace wearstep {


BladeCrossing blade_crossing(const Case& c, const State& s) { return blade_crossing(c, derive_time_step(c, true), s); }

BladeCrossing blade_crossing(const Case& c, const TimeStepInfo& ts, const State& s) {
  BladeCrossing b;
  if (s.blade.F.rows() == 0 || s.particles.size() == 0) return b;
  const MeshThickness t = min_mesh_thickness(s.blade.V_m, s.blade.F);
  b.thickness_m = t.thickness_m;
  b.at_m = t.at_m;
  double r_min = INFINITY, m_min = INFINITY;
  for (std::size_t p = 0; p < s.particles.size(); ++p) {
    // Super-quadrics: the smallest half-extent is the thinnest a particle can be.
    const Vec4& sh = s.particles.shape[p];
    r_min = std::min({r_min, s.particles.radius_m[p], sh[0], sh[1], sh[2]});
    m_min = std::min(m_min, s.particles.mass_kg[p]);
  }
  const bool in_window = s.clock.window_steps_done > 0 && s.clock.window_steps_done < s.clock.window_steps_total;
  const double dt = in_window ? s.clock.dt_s : ts.dt_s;
  // Head-on at the blade's tip speed, plus a fall through the bowl's diameter.
  b.speed_m_s = 2.0 * ts.tip_speed_m_s + std::sqrt(2.0 * c.gravity_m_s2 * c.bowl.diameter_m);
  b.reach_m = b.speed_m_s * (dt + std::sqrt(m_min / c.contact.k_n_N_per_m));
  // The blade contact's distance is unsigned: once the centre reaches the surface the normal
  // turns inward and the particle is pushed on through, however thick the blade.
  b.limit_m = r_min;
  return b;
}

void check_blade_crossing(const Case& c, const TimeStepInfo& ts, const State& s) {
  const BladeCrossing b = blade_crossing(c, ts, s);
  if (!(b.reach_m > b.limit_m)) return;
  std::ostringstream o;
  o.precision(3);
  o << "a particle meeting the blade at " << b.speed_m_s << " m/s reaches " << b.reach_m * 1e3
    << " mm into it (one time step of travel plus the spring's peak overlap), more than the "
    << b.limit_m * 1e3 << " mm (smallest particle radius) at which its centre reaches the surface, where the "
    << "contact turns inward and pushes it through the blade (" << b.thickness_m * 1e3
    << " mm thick at its thinnest, near " << format_mm(b.at_m) << " in the blade frame) and out the other side: "
    << "the step stops before it starts; stiffer springs (contact.k_n_N_per_m) or a smaller time step";
  throw Error(o.str());
}

bool erosion_pending(const State& s) {
  const RunClock& k = s.clock;
  const bool complete = k.window_steps_total > 0 && k.window_steps_done == k.window_steps_total;
  return complete && k.windows_done > 0 && (s.wear.window.empty() || s.wear.window.back() != k.windows_done);
}

WindowResult flow_window(const Case& c, const TimeStepInfo& ts, State& s, const WindowOptions& options) {
  if (erosion_pending(s)) {
    throw Error("its window " + std::to_string(s.clock.windows_done) +
                " is complete but the blade was not eroded yet (a flow member): run wearstep erode on it, "
                "with the other members of its ensemble");
  }
  check_blade_crossing(c, ts, s);
  return run_window(c, ts, s, options);
}

ErodeResult erode_window(const Case& c, const TimeStepInfo& ts, State& s) {
  if (!erosion_pending(s)) throw Error("its window is not complete, or was eroded already: nothing to erode");
  ErodeResult r;
  try {
    r.wear = erode_blade(c, s);
  } catch (const WornThroughError& e) {
    // vertex < 0: erode_blade's own message (a triangle no local remesh could save).
    if (e.vertex < 0) throw WornThroughError(std::string(e.what()) + "; no checkpoint written", e.vertex, e.position_m,
                                             e.thickness_m, e.depth_m);
    throw WornThroughError("the blade wears through at " + format_mm(e.position_m) + " (blade frame) after window " +
                               std::to_string(s.clock.windows_done) + ": " + format_mm(e.depth_m) +
                               " of wear against " + format_mm(e.thickness_m) + " of material; no checkpoint written",
                           e.vertex, e.position_m, e.thickness_m, e.depth_m);
  }
  r.crossing_next = blade_crossing(c, ts, s);
  return r;
}

AdvanceResult advance(const Case& c, const TimeStepInfo& ts, State& s, const WindowOptions& options) {
  AdvanceResult result;
  result.window = flow_window(c, ts, s, options);
  if (result.window.window_complete) {
    ErodeResult e = erode_window(c, ts, s);
    result.wear = std::move(e.wear);
    result.crossing_next = e.crossing_next;
  }
  return result;
}

}  // namespace wearstep
