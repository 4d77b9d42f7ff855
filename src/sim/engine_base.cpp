// The engines' shared state and bookkeeping: construction, histories in and out, the blade
// tally, the health check.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "engine_parts.hpp"
#include "wearstep/core/error.hpp"

namespace wearstep::engine {

void WallSprings::resize(std::size_t n) {
  xi_floor_m.assign(n, Vec3::Zero());
  xi_cylinder_m.assign(n, Vec3::Zero());
  on_floor.assign(n, 0);
  on_cylinder.assign(n, 0);
}

void BladeSlots::resize(std::size_t n) {
  for (int b = 0; b < 2; ++b) {
    slot[b].assign(n * max_blade_contacts_per_particle, BladeSlot{-1, Vec3::Zero(), Vec3::Zero()});
    count[b].assign(n, 0);
  }
  hits.resize(n * max_blade_contacts_per_particle);
}

EngineBase::EngineBase(const Scene& scene, State& state)
    : scene_(scene), s_(state), n_(state.particles.size()), shapes_(scene.superquadric) {
  const auto& P = s_.particles;
  for (std::size_t p = 0; p < n_; ++p) {
    if (P.id[p] != static_cast<std::int64_t>(p)) throw Error("particle ids must equal their index in this version");
  }
  walls_.resize(n_);
  blade_.resize(n_);
  if (scene.half_bowl && scene.has_blade && scene.image_triangle.size() != static_cast<std::size_t>(s_.blade.F.rows()))
    throw Error("half bowl: the scene has no triangle pairing for the blade");
  kin_.resize(n_);
}

void EngineBase::load_histories() {
  pairs_.load(s_.pair_history, scene_.half_bowl, shapes_);
  const auto& W = s_.wall_history;
  for (std::size_t h = 0; h < W.size(); ++h) {
    const auto p = static_cast<std::size_t>(W.particle_id[h]);
    if (p >= n_) throw Error("wall contact history names particle " + std::to_string(p) + " which does not exist");
    switch (static_cast<WallKind>(W.wall[h])) {
      case WallKind::floor: walls_.xi_floor_m[p] = W.xi_m[h]; walls_.on_floor[p] = 1; break;
      case WallKind::cylinder: walls_.xi_cylinder_m[p] = W.xi_m[h]; walls_.on_cylinder[p] = 1; break;
      case WallKind::blade: {
        auto& cnt = blade_.count[blade_.cur][p];
        if (cnt >= max_blade_contacts_per_particle) throw Error("too many blade contacts stored for one particle");
        blade_.of(blade_.cur, p)[cnt] = BladeSlot{W.triangle[h], W.normal[h], W.xi_m[h]};
        ++cnt;
        break;
      }
      default: throw Error("unknown wall kind in contact history");
    }
  }
}

void EngineBase::store_histories() const {
  if (!state_published_) {
    throw Error("internal error: the contact histories were stored after a time step that did not publish the "
                "particle state (Engine::time_step with publish_state false)");
  }
  pairs_.store(s_.pair_history, shapes_);
  WallHistory& W = s_.wall_history;
  W = WallHistory{};
  auto add = [&](std::size_t p, WallKind kind, std::int32_t tri, const Vec3& n, const Vec3& xi) {
    W.particle_id.push_back(static_cast<std::int64_t>(p));
    W.wall.push_back(static_cast<std::int32_t>(kind));
    W.triangle.push_back(tri);
    W.normal.push_back(n);
    W.xi_m.push_back(xi);
  };
  for (std::size_t p = 0; p < n_; ++p) {
    if (walls_.on_floor[p]) add(p, WallKind::floor, -1, Vec3::UnitZ(), walls_.xi_floor_m[p]);
    if (walls_.on_cylinder[p]) {
      const Vec3& x = s_.particles.x_m[p];
      const double rho = std::hypot(x.x(), x.y());
      add(p, WallKind::cylinder, -1, Vec3(-x.x() / rho, -x.y() / rho, 0.0), walls_.xi_cylinder_m[p]);
    }
    for (int c = 0; c < blade_.count[blade_.cur][p]; ++c) {
      const BladeSlot& sl = blade_.of(blade_.cur, p)[c];
      add(p, WallKind::blade, sl.triangle, sl.normal_b, sl.xi_b_m);
    }
  }
}

void EngineBase::rebuild_neighbours() {
  const auto& P = s_.particles;
  pairs_.rebuild(P.x_m, P.radius_m, scene_.skin_m, scene_.half_bowl, shapes_);
  after_rebuild();
  pairs_.set_dashpots(P.mass_kg, scene_.particle_law);
  x_at_build_ = P.x_m;
  ++counters_.neighbour_rebuilds;
}

void EngineBase::finish_particle_forces(const WallTally& tally) {
  blade_.cur = 1 - blade_.cur;
  if (tally.too_many_blade_contacts) {
    throw Error("a particle touches the blade at more than " + std::to_string(max_blade_contacts_per_particle) +
                " places at once: the blade mesh is folded or the particle squeezed into it");
  }
  counters_.max_overlap_wall_m = tally.max_wall_overlap_m;
  counters_.wall_contacts += tally.wall + tally.blade;
  counters_.blade_contacts += tally.blade;
}

void EngineBase::reduce_blade_tally(const std::vector<std::vector<std::int32_t>>* hit_order) {
  // Serial, in particle order: the tallies are plain sums in a fixed order.
  Tally& T = s_.tally;
  const double dt = scene_.dt_s;
  double torque = 0.0;
  const auto add = [&](std::int32_t tri, const BladeHit& h) {
    T.shear_energy_J[tri] += h.shear_J;
    T.shear_block_J[tri] += h.shear_J;
    T.slip_energy_J[tri] += h.slip_J;
    T.normal_impulse_N_s[tri] += h.normal_impulse_N_s;
    T.sliding_distance_m[tri] += h.sliding_m;
    T.contact_time_s[tri] += dt;
    T.contact_steps[tri] += 1;
    T.contacts_started[tri] += h.started ? 1 : 0;
  };
  const auto add_particle = [&](std::size_t p) {
    const int cnt = blade_.count[blade_.cur][p];
    for (int c = 0; c < cnt; ++c) {
      const BladeHit& h = blade_.hits_of(p)[c];
      add(h.triangle, h);
      // Half bowl: the unsimulated half's mirror contact, on the mirrored triangle.
      if (scene_.half_bowl) add(scene_.image_triangle[static_cast<std::size_t>(h.triangle)], h);
      torque += h.torque_z_N_m;
      counters_.max_overlap_blade_m = std::max(counters_.max_overlap_blade_m, h.overlap_m);
    }
  };
  if (hit_order) {
    // The lists of particles touching the blade, each in increasing order, the lists in order.
    for (const auto& hits : *hit_order)
      for (const std::int32_t p : hits) add_particle(static_cast<std::size_t>(p));
  } else {
    for (std::size_t p = 0; p < n_; ++p) add_particle(p);
  }
  // Half bowl: the mirror half turns the blade with the same torque.
  blade_torque_N_m_ = scene_.half_bowl ? 2.0 * torque : torque;
}

void EngineBase::finish_step(double max_speed2) {
  const double dt = scene_.dt_s;
  const double max_speed = std::sqrt(max_speed2);
  counters_.max_speed_m_s = std::max(counters_.max_speed_m_s, max_speed);
  if (scene_.speed_limit_m_s > 0.0 && !(max_speed <= scene_.speed_limit_m_s)) {
    std::ostringstream msg;
    msg.precision(4);
    msg << "the integration went unstable after " << counters_.steps + 1 << " time steps: a particle moves at "
        << max_speed << " m/s, more than " << scene_.speed_limit_m_s
        << " m/s (ten times the fastest speed of the scene); the time step " << dt
        << " s is too large for the springs, or a contact exploded";
    throw Error(msg.str());
  }
  ++counters_.steps;
}

}  // namespace wearstep::engine
