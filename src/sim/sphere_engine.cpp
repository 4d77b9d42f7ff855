#include "sphere_engine.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "wearstep/core/error.hpp"
#include "wearstep/core/prefetch.hpp"

namespace wearstep::engine {

SphereEngine::SphereEngine(const Scene& scene, State& state) : EngineBase(scene, state) {
  if (scene.half_bowl) wrapped_.assign(n_, 0);
  sum_.resize(n_);
  rebuild_neighbours();
  load_histories();
  if (!scene.half_bowl) walk_max_disp2_ = drift_all(false, nullptr);  // the first step's drift
}

void SphereEngine::time_step(double blade_angle_after_rad, bool publish_state) {
  // The half bowl's drift reads the state's arrays, so its walk always writes them.
  publish_ = scene_.half_bowl || publish_state;
  // Half kick and drift: in the full bowl the last walk (or the constructor) did it already;
  // the half bowl does it now, since the seam crossing needs the whole drift first.
  const double max_disp2 = scene_.half_bowl ? drift_and_wrap() : walk_max_disp2_;
  if (4.0 * max_disp2 > scene_.skin_m * scene_.skin_m) {
    if (!scene_.half_bowl) take_drifted_positions();
    rebuild_neighbours();
  }
  s_.blade.angle_rad = blade_angle_after_rad;
  const double max_speed2 =
      scene_.half_bowl ? force_walk<true>(blade_angle_after_rad) : force_walk<false>(blade_angle_after_rad);
  reduce_blade_tally(&ranges_.hits);
  state_published_ = publish_;
  finish_step(max_speed2);
}

double SphereEngine::drift_all(bool write_positions, bool* crossed_seam) {
  auto& P = s_.particles;
  double max_disp2 = 0.0;
  int crossed = 0;
#pragma omp parallel for schedule(static) reduction(max : max_disp2, crossed)
  for (std::size_t p = 0; p < n_; ++p) {
    Vec3 a, alpha;
    accelerations(p, P.force_N[p], P.torque_N_m[p], a, alpha);
    const Vec3 x = drift(p, a, alpha, P.v_m_s[p], P.omega_rad_s[p], P.x_m[p], P.radius_m[p], max_disp2);
    if (write_positions) P.x_m[p] = x;
    if (x.y() < 0.0) crossed = 1;
  }
  if (crossed_seam) *crossed_seam = crossed != 0;
  return max_disp2;
}

double SphereEngine::drift_and_wrap() {
  bool crossed = false;
  const double max_disp2 = drift_all(true, &crossed);
  if (crossed) wrap_across_seam();
  return max_disp2;
}

void SphereEngine::take_drifted_positions() {
  // The list is built from the state's positions: give it the drifted ones now (the walk
  // writes the same values again).
  auto& P = s_.particles;
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n_; ++p) P.x_m[p] = kin_[p].x_m;
}

inline void SphereEngine::accelerations(std::size_t p, const Vec3& f, const Vec3& t, Vec3& a, Vec3& alpha) const {
  // One division per body quantity, not one per component (divisions are the slowest
  // arithmetic of the kick and drift).
  const auto& P = s_.particles;
  a = f * (1.0 / P.mass_kg[p]);
  alpha = t * (1.0 / P.inertia_kg_m2[p].x());
}

inline Vec3 SphereEngine::drift(std::size_t p, const Vec3& a, const Vec3& alpha, const Vec3& v, const Vec3& w,
                                const Vec3& x, double radius_m, double& max_disp2) {
  // (The half-step velocities live in the packed record until the walk's kick writes the
  // state's velocities from them.)
  const auto& P = s_.particles;
  const double dt = scene_.dt_s, half = 0.5 * dt;
  const Vec3 v_half = v + half * a;
  const Vec3 w_half = w + half * alpha;
  const Vec3 x_new = x + dt * v_half;
  kin_[p] = Kinematics{x_new, radius_m, v_half + half * a, w_half + half * alpha, v_half, w_half};
  sum_[p] = ForceSum{P.mass_kg[p] * scene_.gravity_m_s2, Vec3::Zero()};
  max_disp2 = std::max(max_disp2, (x_new - x_at_build_[p]).squaredNorm());
  return x_new;
}

inline ContactOutput SphereEngine::pair_law(std::size_t k, double overlap_m, const Vec3& n, const Vec3& arm_a,
                                            const Vec3& arm_b, const Kinematics& A, const Kinematics& B) {
  return apply_pair_law(scene_.particle_law, scene_.dt_s, pairs_, k, overlap_m, n, arm_a, arm_b, A, B);
}

// Seam: the half bowl's image pairs exist (a separate instance, so the full bowl's loop carries
// no test of the image flag).
template <bool Seam>
inline bool SphereEngine::evaluate_pair(std::size_t k, std::size_t a, PairEval& ev) {
  const std::int32_t b = pairs_.list.j[k];
  const Kinematics& A = kin_[a];
  const Kinematics& B = kin_[static_cast<std::size_t>(b)];
  const bool image = Seam && pairs_.list.image[k] != 0;
  Vec3 d;
  if constexpr (Seam)
    d = A.x_m - (image ? half_turn(B.x_m) : B.x_m);
  else
    d = A.x_m - B.x_m;
  const double r_sum = A.radius_m + B.radius_m;
  const double dist2 = d.squaredNorm();
  if (dist2 >= r_sum * r_sum || dist2 == 0.0) {
    if (pairs_.touching[k]) pairs_.drop_spring(k);
    return false;
  }
  const double dist = std::sqrt(dist2);
  const Vec3 n = d * (1.0 / dist);  // from b towards a (one division, not three)
  const double overlap = r_sum - dist;
  ev.overlap_m = overlap;
  // The sphere's contact point sits in the middle of the overlap.
  const Vec3 arm_a = -(A.radius_m - 0.5 * overlap) * n, arm_b = (B.radius_m - 0.5 * overlap) * n;
  if constexpr (Seam) {
    if (image) {
      // Pair (a, image of b): n, arm_b and b's kinematics in the image's frame. The force on b
      // is the half turn of the reaction on its image; a particle touching its own image takes
      // the force once (the full bowl gives the mirror the mirrored force, no second force on a).
      const Kinematics B_image{half_turn(B.x_m), B.radius_m, half_turn(B.v_pred_m_s), half_turn(B.w_pred_rad_s),
                               half_turn(B.v_half_m_s), half_turn(B.w_half_rad_s)};
      const ContactOutput out = pair_law(k, overlap, n, arm_a, arm_b, A, B_image);
      ev.on_a = Contribution{out.force_N, arm_a.cross(out.force_N)};
      ev.b_gets = a != static_cast<std::size_t>(b);
      const Vec3 reaction = -out.force_N;
      ev.on_b = ev.b_gets ? Contribution{half_turn(reaction), half_turn(arm_b.cross(reaction))}
                          : Contribution{Vec3::Zero(), Vec3::Zero()};
      return true;
    }
  }
  const ContactOutput out = pair_law(k, overlap, n, arm_a, arm_b, A, B);
  ev.on_a = Contribution{out.force_N, arm_a.cross(out.force_N)};
  ev.on_b = Contribution{-out.force_N, arm_b.cross(Vec3(-out.force_N))};
  ev.b_gets = true;
  return true;
}

template <bool Seam>
double SphereEngine::force_walk(double angle_rad) {
  // Each particle's force is gravity, then its pair parts in increasing partner index, then
  // floor, cylinder and blade: a fixed order whatever the thread count or the ranges. sum_[q]
  // starts at gravity (the drift) and takes the parts of the pairs (p, q), p < q, as they are
  // evaluated: first those from earlier ranges, then those of q's range in walk order, both in
  // increasing p. (The b side takes -F, and f + (-F) is f - F exactly.)
  const BladePose pose = BladePose::at(angle_rad);
  const std::size_t n_ranges = ranges_.count();
  std::int64_t touching = 0, wall_count = 0, blade_count = 0;
  int too_many_blade_contacts = 0;
  double max_overlap = counters_.max_overlap_particle_m, max_wall_overlap = counters_.max_overlap_wall_m;
  double max_speed2 = 0.0, max_disp2 = 0.0;  // max_disp2: of the next step's drift (full bowl)
#pragma omp parallel reduction(+ : touching, wall_count, blade_count) \
    reduction(max : too_many_blade_contacts, max_overlap, max_wall_overlap, max_speed2, max_disp2)
  {
    evaluate_crossing_pairs<Seam>(touching, max_overlap);
    // (implicit barrier) Then each range in order; any team size walks all ranges.
    WallTally wt;
    wt.max_wall_overlap_m = max_wall_overlap;
    for (auto r = static_cast<std::size_t>(omp_get_thread_num()); r < n_ranges;
         r += static_cast<std::size_t>(omp_get_num_threads()))
      walk_range<Seam>(r, pose, wt, touching, max_overlap, max_speed2, max_disp2);
    wall_count += wt.wall;
    blade_count += wt.blade;
    too_many_blade_contacts = std::max(too_many_blade_contacts, wt.too_many_blade_contacts);
    max_wall_overlap = std::max(max_wall_overlap, wt.max_wall_overlap_m);
  }
  counters_.pair_contacts += touching;
  counters_.max_overlap_particle_m = max_overlap;
  finish_particle_forces(WallTally{wall_count, blade_count, too_many_blade_contacts, max_wall_overlap});
  if constexpr (!Seam) walk_max_disp2_ = max_disp2;
  return max_speed2;
}

// The pairs across ranges, both parts kept (a worksharing loop of the walk's parallel region).
template <bool Seam>
void SphereEngine::evaluate_crossing_pairs(std::int64_t& touching, double& max_overlap) {
  const std::size_t n_cross = ranges_.crossing.size();
#pragma omp for schedule(static)
  for (std::size_t c = 0; c < n_cross; ++c) {
    const auto k = static_cast<std::size_t>(ranges_.crossing[c]);
    PairEval ev;
    SphereRanges::CrossParts& cp = ranges_.cross_parts[c];
    if (evaluate_pair<Seam>(k, static_cast<std::size_t>(pairs_.list.i[k]), ev)) {
      ++touching;
      max_overlap = std::max(max_overlap, ev.overlap_m);
      cp = SphereRanges::CrossParts{ev.on_a, ev.on_b, true, ev.b_gets};
    } else {
      cp.touching = false;
      cp.b_gets = false;
    }
  }
}

// One range's walk: each particle's force sum, walls and blade, second half kick and (full
// bowl) the next step's drift.
template <bool Seam>
void SphereEngine::walk_range(std::size_t r, const BladePose& pose, WallTally& wt, std::int64_t& touching,
                              double& max_overlap, double& max_speed2, double& max_disp2) {
  auto& P = s_.particles;
  const double half = 0.5 * scene_.dt_s;
  const std::size_t p_begin = ranges_.start[r], p_end = ranges_.start[r + 1];
  const std::size_t n_cross = ranges_.crossing.size();
  const double walk_start_s = omp_get_wtime();  // (for the next cut only)
  // The second particles' parts of the pairs from earlier ranges, in list order (for each
  // particle, increasing first particle).
  for (std::size_t c = 0; c < n_cross; ++c) {
    const SphereRanges::CrossParts& cp = ranges_.cross_parts[c];
    if (!cp.b_gets) continue;
    const auto q = static_cast<std::size_t>(pairs_.list.j[static_cast<std::size_t>(ranges_.crossing[c])]);
    if (q < p_begin || q >= p_end) continue;
    sum_[q].force_N += cp.on_b.force_N;
    sum_[q].torque_N_m += cp.on_b.torque_N_m;
  }
  std::size_t c = ranges_.cross_first[r];  // this range's next pair across
  std::vector<std::int32_t>& hits = ranges_.hits[r];
  hits.clear();
  const int nxt = 1 - blade_.cur;
  const bool publish = Seam || publish_;
  for (std::size_t p = p_begin; p < p_end; ++p) {
    // A partner's data is usually first needed here (partners above p have not been visited):
    // ask for the partners of a particle a few places ahead now, so the loads overlap instead
    // of stalling one by one. Prefetches change no result.
    if (p + prefetch_ahead < p_end) prefetch_partners(p + prefetch_ahead);
    // Gravity and the parts of the pairs (q, p), q < p, then p's own pairs (p, q) in list
    // order (increasing q).
    Vec3 f = sum_[p].force_N;
    Vec3 t = sum_[p].torque_N_m;
    const auto k_end = static_cast<std::size_t>(pairs_.list.first[p + 1]);
    for (auto k = static_cast<std::size_t>(pairs_.list.first[p]); k < k_end; ++k) {
      const auto q = static_cast<std::size_t>(pairs_.list.j[k]);
      if (q < p_end) {
        // Inside the range: q's part goes to q's sum, which q reads when the walk gets there.
        PairEval ev;
        if (evaluate_pair<Seam>(k, p, ev)) {
          ++touching;
          max_overlap = std::max(max_overlap, ev.overlap_m);
          f += ev.on_a.force_N;
          t += ev.on_a.torque_N_m;
          if (ev.b_gets) {
            sum_[q].force_N += ev.on_b.force_N;
            sum_[q].torque_N_m += ev.on_b.torque_N_m;
          }
        }
      } else {
        // Across ranges: evaluated before the walk.
        const SphereRanges::CrossParts& cp = ranges_.cross_parts[c++];
        if (cp.touching) {
          f += cp.on_a.force_N;
          t += cp.on_a.torque_N_m;
        }
      }
    }
    wall_forces(p, pose, f, t, wt);
    if (blade_.count[nxt][p] != 0) hits.push_back(static_cast<std::int32_t>(p));
    // The second half kick: nothing later in this walk reads p's velocity or force (pairs read
    // the packed kinematics of the drift), nor p's packed record.
    const Kinematics& kin = kin_[p];
    Vec3 a, alpha;
    accelerations(p, f, t, a, alpha);
    const Vec3 v = kin.v_half_m_s + half * a;
    const Vec3 w = kin.w_half_rad_s + half * alpha;
    if (publish) {  // (the state's arrays: written only where the caller will read them)
      P.x_m[p] = kin.x_m;
      P.force_N[p] = f;
      P.torque_N_m[p] = t;
      P.v_m_s[p] = v;
      P.omega_rad_s[p] = w;
    }
    max_speed2 = std::max(max_speed2, v.squaredNorm());
    // Full bowl: the next step's half kick and drift, now, while p's lines are at hand (the
    // half bowl's seam crossing needs the whole drift first).
    if constexpr (!Seam) drift(p, a, alpha, v, w, kin.x_m, kin.radius_m, max_disp2);
  }
  ranges_.clock[r].walk_s += omp_get_wtime() - walk_start_s;
}

inline void SphereEngine::prefetch_partners(std::size_t p) const {
  const auto k_end = static_cast<std::size_t>(pairs_.list.first[p + 1]);
  for (auto k = static_cast<std::size_t>(pairs_.list.first[p]); k < k_end; ++k) {
    const char* line = reinterpret_cast<const char*>(&kin_[static_cast<std::size_t>(pairs_.list.j[k])]);
    prefetch_line(line);
    prefetch_line(line + 64);
    // The spring, the dashpots and the partner's force sum matter only if the pair touches:
    // guess from the last step.
    if (pairs_.touching[k]) {
      prefetch_line(&pairs_.xi_m[k]);
      prefetch_line(&pairs_.dashpots[k]);
      prefetch_line(&sum_[static_cast<std::size_t>(pairs_.list.j[k])]);
    }
  }
}

// Floor, cylinder and blade on sphere p (after its pair forces): adds to f and t, writes the
// wall springs and blade slots of p.
inline void SphereEngine::wall_forces(std::size_t p, const BladePose& pose, Vec3& f, Vec3& t, WallTally& tally) {
  // p's own kinematics from its packed record (the same values as the state's arrays before the
  // kick, in the lines the walk already holds).
  const Kinematics& kin = kin_[p];
  const double dt = scene_.dt_s;
  const ContactParameters& wall = scene_.wall_law;
  const double r = kin.radius_m;
  const double m = s_.particles.mass_kg[p];
  const Vec3& x = kin.x_m;
  const int old = blade_.cur, nxt = 1 - blade_.cur;
  // Floor z = 0.
  if (scene_.has_floor && x.z() < r) {
    const double overlap = r - x.z();
    const Vec3 n = Vec3::UnitZ();
    apply_wall_law(wall, dt, overlap, n, -(r - 0.5 * overlap) * n, kin, m, walls_.xi_floor_m[p], f, t);
    tally.max_wall_overlap_m = std::max(tally.max_wall_overlap_m, overlap);
    walls_.on_floor[p] = 1;
    ++tally.wall;
  } else if (walls_.on_floor[p]) {  // (written only when set: most particles are off the floor)
    walls_.on_floor[p] = 0;
    walls_.xi_floor_m[p].setZero();
  }
  // Cylinder wall: contact when the particle reaches past the bowl radius.
  // Cheap squared test first; hypot only for the particles near the wall.
  const double inner = scene_.bowl_radius_m - r;
  const bool near_wall = inner <= 0.0 || x.x() * x.x() + x.y() * x.y() > 0.999 * inner * inner;
  const double rho = near_wall ? std::hypot(x.x(), x.y()) : 0.0;
  if (scene_.has_cylinder && near_wall && rho + r > scene_.bowl_radius_m && rho > 0.0) {
    const double overlap = rho + r - scene_.bowl_radius_m;
    const Vec3 n(-x.x() / rho, -x.y() / rho, 0.0);
    apply_wall_law(wall, dt, overlap, n, -(r - 0.5 * overlap) * n, kin, m, walls_.xi_cylinder_m[p], f, t);
    tally.max_wall_overlap_m = std::max(tally.max_wall_overlap_m, overlap);
    walls_.on_cylinder[p] = 1;
    ++tally.wall;
  } else if (walls_.on_cylinder[p]) {
    walls_.on_cylinder[p] = 0;
    walls_.xi_cylinder_m[p].setZero();
  }
  // Blade, found in its own frame.
  std::uint8_t n_new = 0;
  // (The box test first, here: most particles are nowhere near the blade.)
  if (scene_.has_blade && scene_.blade->may_touch(rotate_z(x, pose.cos, -pose.sin), r)) {
    try {
      const int found = blade_contacts(
          scene_, pose, SphereMotion{x, kin.v_pred_m_s, kin.w_pred_rad_s, kin.v_half_m_s, kin.w_half_rad_s, r, m},
          blade_.of(old, p), blade_.count[old][p], blade_.of(nxt, p), blade_.hits_of(p), f, t);
      n_new = static_cast<std::uint8_t>(found);
      tally.blade += found;
    } catch (...) {
      // Exceptions must not leave an OpenMP region: flag it and throw after the loop.
      tally.too_many_blade_contacts = 1;
    }
  }
  blade_.count[nxt][p] = n_new;
}

}  // namespace wearstep::engine
