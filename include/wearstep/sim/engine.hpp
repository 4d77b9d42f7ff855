#pragma once
// The DEM engine: advances a State one time step at a time with velocity Verlet. It owns the
// working arrays (Verlet list, contact slots, packed kinematics) and is one of two engines
// behind this interface, chosen by the scene: spheres (src/sim/sphere_engine.hpp) or
// super-quadrics (src/sim/superquadric_engine.hpp); what they share is in
// src/sim/engine_parts.hpp.
#include <cstdint>
#include <memory>

#include "wearstep/core/contact_counters.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep {

namespace engine {
class EngineBase;
}

struct EngineCounters {
  std::int64_t steps = 0;
  std::int64_t pair_contacts = 0;      // (pair contact, step) evaluations
  std::int64_t wall_contacts = 0;      // floor + cylinder + blade evaluations
  std::int64_t blade_contacts = 0;
  std::int64_t neighbour_rebuilds = 0;
  // Largest values seen, for the health checks of a window.
  double max_speed_m_s = 0.0;
  double max_overlap_particle_m = 0.0;
  double max_overlap_wall_m = 0.0;     // floor and cylinder
  double max_overlap_blade_m = 0.0;
  // Super-quadric contact detection (zero for spheres).
  ContactCounters shape;
};

class Engine {
 public:
  // Reads particles, histories and blade angle from `state`; `scene` and `state` must outlive
  // the engine.
  Engine(const Scene& scene, State& state);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // Advances one time step; the blade moves to `blade_angle_after_rad` during it. Blade contact
  // tallies go to state.tally, blade torque of this step to last_blade_torque_N_m(). After a
  // step with publish_state true the state holds the end-of-step particles (positions,
  // velocities, forces) and may be read, but not changed: the engine may have started the next
  // step from them. With publish_state false the engine may leave the state's particle arrays
  // at an earlier step's values (the sphere engine in the full bowl then skips five stores per
  // particle); the results of later steps are the same bits either way, so a loop publishes
  // only its last step, before the state is read or the histories stored.
  void time_step(double blade_angle_after_rad, bool publish_state = true);

  // Writes the contact histories back into state.pair_history / state.wall_history. The last
  // step must have published the state (throws otherwise).
  void store_histories() const;

  double last_blade_torque_N_m() const;
  const EngineCounters& counters() const;

 private:
  std::unique_ptr<engine::EngineBase> impl_;
};

}  // namespace wearstep
