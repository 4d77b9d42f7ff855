#include "wearstep/sim/engine.hpp"

#include "sphere_engine.hpp"
#include "superquadric_engine.hpp"

namespace wearstep {

Engine::Engine(const Scene& scene, State& state) {
  if (scene.superquadric)
    impl_ = std::make_unique<engine::SuperquadricEngine>(scene, state);
  else
    impl_ = std::make_unique<engine::SphereEngine>(scene, state);
}

Engine::~Engine() = default;

void Engine::time_step(double blade_angle_after_rad, bool publish_state) {
  impl_->time_step(blade_angle_after_rad, publish_state);
}
void Engine::store_histories() const { impl_->store_histories(); }
double Engine::last_blade_torque_N_m() const { return impl_->last_blade_torque_N_m(); }
const EngineCounters& Engine::counters() const { return impl_->counters(); }

}  // namespace wearstep
