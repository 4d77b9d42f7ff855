#include "superquadric_engine.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <omp.h>

#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/core/prefetch.hpp"

namespace wearstep::engine {

SuperquadricEngine::SuperquadricEngine(const Scene& scene, State& state) : EngineBase(scene, state) {
  const auto& P = s_.particles;
  f_new_.assign(n_, Vec3::Zero());
  t_new_.assign(n_, Vec3::Zero());
  shape_.resize(n_);
  factors_.resize(n_);
  q_.resize(n_);
  rot_.resize(n_);
  omega_body_.assign(n_, Vec3::Zero());
  motion_.assign(n_, Motion{Vec3::Zero(), 0.0});
  for (std::size_t p = 0; p < n_; ++p) {
    shape_[p] = particle_shape(P, p);
    factors_[p] = superquadric_factors(shape_[p]);
    // Pair and wall tests take the state's radius as the bounding radius.
    if (!(P.radius_m[p] >= factors_[p].bounding_radius_m * (1.0 - 1e-12)))
      throw Error("particle " + std::to_string(p) + ": its radius_m is smaller than its super-quadric's bounding radius");
    q_[p] = particle_orientation(P, p);
    rot_[p] = q_[p].normalized().toRotationMatrix();
  }
  thread_counters_.resize(static_cast<std::size_t>(std::max(1, omp_get_max_threads())));
  rebuild_neighbours();
  load_histories();
}

void SuperquadricEngine::time_step(double blade_angle_after_rad, bool /*publish_state*/) {
  const double max_disp2 = drift_phase();
  if (scene_.half_bowl) wrap_across_seam();
  s_.blade.angle_rad = blade_angle_after_rad;
  if (4.0 * max_disp2 > scene_.skin_m * scene_.skin_m) rebuild_neighbours();
  pair_forces();
  particle_forces(blade_angle_after_rad);
  const double max_speed2 = kick_phase();
  merge_search_counters();
  reduce_blade_tally(nullptr);
  finish_step(max_speed2);
}

void SuperquadricEngine::after_rebuild() {
  build_pair_incidence(pairs_.list, n_, incidence_);
  // Contributions are written before they are read (touching pairs only): size them only.
  const std::size_t m = pairs_.size();
  contribution_.resize(2 * m);
  contribution_on_.assign(2 * m, 0);
}

double SuperquadricEngine::drift_phase() {
  auto& P = s_.particles;
  const double dt = scene_.dt_s, half = 0.5 * dt;
  double max_disp2 = 0.0;
  // Half kick and drift of position and orientation; predicted end-of-step velocities. The
  // particles go in twos through the rotation integrator (rotation_drift_pair: the same results,
  // its two chains of dependent operations overlapped).
  const std::size_t n_twos = (n_ + 1) / 2;
#pragma omp parallel for schedule(static) reduction(max : max_disp2)
  for (std::size_t t = 0; t < n_twos; ++t) {
    const std::size_t p0 = 2 * t, n_here = std::min<std::size_t>(2, n_ - p0);
    RotationState rs[2];
    const Vec3* I[2];
    const Vec3* T[2];
    Vec3 a[2];
    for (std::size_t i = 0; i < n_here; ++i) {
      const std::size_t p = p0 + i;
      a[i] = P.force_N[p] / P.mass_kg[p];
      P.v_m_s[p] += half * a[i];
      const Vec3 x_old = P.x_m[p];
      P.x_m[p] += dt * P.v_m_s[p];
      motion_[p].drift_m = P.x_m[p] - x_old;
      rs[i] = RotationState{q_[p], q_[p].conjugate() * P.omega_rad_s[p]};
      I[i] = &P.inertia_kg_m2[p];
      T[i] = &P.torque_N_m[p];
    }
    if (n_here == 2)
      rotation_drift_pair(rs, I, T, dt);
    else
      rotation_drift(rs[0], *I[0], *T[0], dt);
    for (std::size_t i = 0; i < n_here; ++i) {
      const std::size_t p = p0 + i;
      const Vec3 v_pred = P.v_m_s[p] + half * a[i];
      {
        // Bound on the angle of the drift's rotation q_old^-1 q_new, 2 atan2(|v|, |w|) <= 2 |v| / |w|
        // (a step turns a particle by far less than a radian; the exact angle past 0.1 of |w|).
        const Quat dq = q_[p].conjugate() * rs[i].q;
        const double sv = dq.vec().norm(), cw = std::abs(dq.w());
        const double angle = sv < 0.1 * cw ? 2.0 * sv / cw : 2.0 * std::atan2(sv, cw);
        motion_[p].turn_rad = angle * (1.0 + 1e-9) + 1e-15;
      }
      q_[p] = rs[i].q;
      rot_[p] = rs[i].q.normalized().toRotationMatrix();
      omega_body_[p] = rs[i].omega_body_rad_s;
      kin_[p] = Kinematics{P.x_m[p], P.radius_m[p], v_pred,
                           rs[i].q * rotation_predict_omega_body(rs[i], *I[i], P.torque_N_m[p], dt), P.v_m_s[p],
                           rs[i].q * rs[i].omega_body_rad_s};
      max_disp2 = std::max(max_disp2, (P.x_m[p] - x_at_build_[p]).squaredNorm());
    }
  }
  return max_disp2;
}

void SuperquadricEngine::pair_forces() {
  const ShapeContactOptions& opts = scene_.sq_options;
  const std::size_t m = pairs_.size();
  std::int64_t touching = 0;
  double max_overlap = counters_.max_overlap_particle_m;
#pragma omp parallel reduction(+ : touching) reduction(max : max_overlap)
  {
    ContactCounters& cc = thread_counters_[static_cast<std::size_t>(omp_get_thread_num())].c;
#pragma omp for schedule(dynamic, 1024)
    for (std::size_t k = 0; k < m; ++k) {
      // The second particle's records are scattered: ask for those of a pair a few ahead (the
      // first particle's come in order). Prefetches change no result.
      if (k + prefetch_ahead < m) {
        const auto q = static_cast<std::size_t>(pairs_.list.j[k + prefetch_ahead]);
        const char* line = reinterpret_cast<const char*>(&kin_[q]);
        prefetch_line(line);
        prefetch_line(line + 64);
        prefetch_line(&shape_[q]);
        prefetch_line(&rot_[q]);
        prefetch_line(reinterpret_cast<const char*>(&rot_[q]) + 64);
        prefetch_line(&motion_[q]);
      }
      const std::int32_t a = pairs_.list.i[k], b = pairs_.list.j[k];
      const Kinematics& ka = kin_[static_cast<std::size_t>(a)];
      // Half bowl: a pair with b's image takes b turned by the half turn (position, velocities,
      // orientation); b's body frame, and so the pair's warm start, turns with it.
      const bool image = scene_.half_bowl && pairs_.list.image[k] != 0;
      Kinematics kb_image;
      Eigen::Matrix3d rot_b_image;
      if (image) {
        const Kinematics& B = kin_[static_cast<std::size_t>(b)];
        kb_image = Kinematics{half_turn(B.x_m), B.radius_m, half_turn(B.v_pred_m_s), half_turn(B.w_pred_rad_s),
                              half_turn(B.v_half_m_s), half_turn(B.w_half_rad_s)};
        rot_b_image = half_turn_rotation(rot_[b]);
      }
      const Kinematics& kb = image ? kb_image : kin_[static_cast<std::size_t>(b)];
      const Eigen::Matrix3d& rot_b = image ? rot_b_image : rot_[b];
      const Vec3 d = ka.x_m - kb.x_m;
      const double r_sum = ka.radius_m + kb.radius_m;  // bounding spheres
      // Warm starts are kept exactly while the bounding spheres overlap (touching or not: a
      // separating direction found last step usually proves separation again at once). Such
      // pairs are always in the neighbour list, so the warm starts depend on the trajectory
      // alone, not on when the list was rebuilt, and the checkpoint stores them all.
      if (!(d.squaredNorm() < r_sum * r_sum)) {
        if (pairs_.touching[k]) deactivate_pair(k);
        if (pairs_.gap_m[k] != 0.0) pairs_.gap_m[k] = 0.0;  // (written only when set: most pairs stay apart)
        if (!pairs_.warm_start[k].empty()) pairs_.warm_start[k] = WarmStart{};
        if (pairs_.warm_start_step[k].squaredNorm() != 0.0) pairs_.warm_start_step[k].setZero();
        continue;
      }
      // Certified gap: a separation g proven along some direction n shrinks by at most the
      // relative displacement plus each body's rotation angle times its bounding radius (no
      // point of a body moves further). While the gap outlasts that motion the pair cannot
      // touch, and the search is skipped (warm start kept as it is).
      if (pairs_.gap_m[k] > 0.0) {
        const Motion& ma = motion_[static_cast<std::size_t>(a)];
        const Motion& mb = motion_[static_cast<std::size_t>(b)];
        const Vec3 drift_b = image ? half_turn(mb.drift_m) : mb.drift_m;
        const double motion =
            ((ma.drift_m - drift_b).norm() + ka.radius_m * ma.turn_rad + kb.radius_m * mb.turn_rad) * (1.0 + 1e-9);
        if (pairs_.gap_m[k] > motion) {
          pairs_.gap_m[k] -= motion;
          continue;
        }
      }
      // A pair that touched at the last two steps starts where its normal is heading
      // (extrapolated_warm_start); the step is zero otherwise.
      const WarmStart last = pairs_.warm_start[k];
      const WarmStart start = extrapolated_warm_start(last, pairs_.warm_start_step[k]);
      const bool active = pairs_.touching[k] != 0;
      const ShapeContact c = superquadric_pair_contact(shape_[a], ka.x_m, rot_[a], shape_[b], kb.x_m, rot_b, opts,
                                                       last.empty() ? nullptr : &start, &cc);
      pairs_.warm_start[k] = c.warm_start;  // zero when the oriented boxes already separate them
      if (c.touching && active)
        pairs_.warm_start_step[k] = warm_start_step(last, c.warm_start);
      else if (pairs_.warm_start_step[k].squaredNorm() != 0.0)
        pairs_.warm_start_step[k].setZero();  // (written only when set, as above)
      if (!c.touching) {
        // f < 0 at the reported direction proves a gap of -f (less a margin for rounding).
        pairs_.gap_m[k] = std::max(0.0, -c.overlap_m * (1.0 - 1e-9) - 1e-12 * r_sum);
        deactivate_pair(k);
        continue;
      }
      pairs_.gap_m[k] = 0.0;
      ++touching;
      max_overlap = std::max(max_overlap, c.overlap_m);
      // c.normal points from b towards a; the force acts at the midpoint of the deepest points.
      apply_pair_law(k, a, b, image, c.overlap_m, c.normal, c.point_m - ka.x_m, c.point_m - kb.x_m, kb);
    }
  }
  counters_.pair_contacts += touching;
  counters_.max_overlap_particle_m = max_overlap;
}


inline void SuperquadricEngine::apply_pair_law(std::size_t k, std::int32_t a, std::int32_t b, bool image,
                                               double overlap_m, const Vec3& n, const Vec3& arm_a, const Vec3& arm_b,
                                               const Kinematics& B) {
  const Kinematics& A = kin_[static_cast<std::size_t>(a)];
  const ContactOutput out =
      engine::apply_pair_law(scene_.particle_law, scene_.dt_s, pairs_, k, overlap_m, n, arm_a, arm_b, A, B);
  const std::int32_t ei = incidence_.slot_i[k], ej = incidence_.slot_j[k];
  const Vec3 reaction = -out.force_N;
  contribution_[ei] = Contribution{out.force_N, arm_a.cross(out.force_N)};
  contribution_on_[ei] = 1;
  if (!image) {
    contribution_[ej] = Contribution{reaction, arm_b.cross(reaction)};
    contribution_on_[ej] = 1;
  } else if (a != b) {
    // The reaction on b's image, turned back to b. A particle touching its own image takes the
    // force once (the full bowl gives the mirror the mirrored force, no second force on a).
    contribution_[ej] = Contribution{half_turn(reaction), half_turn(arm_b.cross(reaction))};
    contribution_on_[ej] = 1;
  }
}

void SuperquadricEngine::turn_own_records(std::size_t p) {
  auto& P = s_.particles;
  P.v_m_s[p] = half_turn(P.v_m_s[p]);
  P.omega_rad_s[p] = half_turn(P.omega_rad_s[p]);
  // The half turn about z as a quaternion is (0, 0, 0, 1): its product permutes and negates the
  // components, exactly. The spin in the body frame does not change.
  q_[p] = Quat(0.0, 0.0, 0.0, 1.0) * q_[p];
  rot_[p] = half_turn_rotation(rot_[p]);
  P.orientation[p] = Vec4(q_[p].w(), q_[p].x(), q_[p].y(), q_[p].z());
  motion_[p].drift_m = half_turn(motion_[p].drift_m);
}

void SuperquadricEngine::swap_own_pair_records(std::size_t k, std::size_t k2) {
  std::swap(contribution_on_[incidence_.slot_i[k]], contribution_on_[incidence_.slot_i[k2]]);
  std::swap(contribution_on_[incidence_.slot_j[k]], contribution_on_[incidence_.slot_j[k2]]);
}

void SuperquadricEngine::gather_pair_forces(std::size_t p, Vec3& f, Vec3& t) const {
  // Pairs, in increasing partner index: a fixed order whatever the thread count.
  // (The j side holds -F: f + (-F) is f - F exactly.) Sums in locals: f and t may alias nothing.
  Vec3 fs = f, ts = t;
  const std::int32_t end = incidence_.start[p + 1];
  for (std::int32_t e = incidence_.start[p]; e < end; ++e) {
    if (!contribution_on_[e]) continue;
    fs += contribution_[e].force_N;
    ts += contribution_[e].torque_N_m;
  }
  f = fs;
  t = ts;
}

void SuperquadricEngine::particle_forces(double angle_rad) {
  const BladePose pose = BladePose::at(angle_rad);
  const auto& P = s_.particles;
  const double dt = scene_.dt_s;
  const ContactParameters& wall = scene_.wall_law;
  const int old = blade_.cur, nxt = 1 - blade_.cur;
  std::int64_t wall_count = 0, blade_count = 0;
  int too_many_blade_contacts = 0;
  double max_wall_overlap = counters_.max_overlap_wall_m;

#pragma omp parallel reduction(+ : wall_count, blade_count) reduction(max : too_many_blade_contacts, max_wall_overlap)
  {
    ContactCounters& cc = thread_counters_[static_cast<std::size_t>(omp_get_thread_num())].c;
#pragma omp for schedule(dynamic, 256)
    for (std::size_t p = 0; p < n_; ++p) {
      const Kinematics& kin = kin_[p];
      const double R = kin.radius_m;  // bounding radius
      const double m = P.mass_kg[p];
      const Vec3& x = kin.x_m;
      Vec3 f = m * scene_.gravity_m_s2;
      Vec3 t = Vec3::Zero();
      gather_pair_forces(p, f, t);
      // A still wall: the contact when the bounding sphere reaches it, else no spring.
      auto still_wall = [&](bool in_reach, auto&& contact, Vec3& xi, std::uint8_t& active) {
        active = 0;
        if (in_reach) {
          const ShapeContact c = contact();
          if (c.touching) {
            apply_wall_law(wall, dt, c.overlap_m, c.normal, c.point_m - x, kin, m, xi, f, t);
            max_wall_overlap = std::max(max_wall_overlap, c.overlap_m);
            active = 1;
            ++wall_count;
          }
        }
        if (!active) xi.setZero();
      };
      // Floor z = 0 (closed form: the support point in -z), then the cylinder wall.
      still_wall(scene_.has_floor && x.z() < R,
                 [&] { return superquadric_plane_contact(shape_[p], x, q_[p], Vec3::Zero(), Vec3::UnitZ()); },
                 walls_.xi_floor_m[p], walls_.on_floor[p]);
      const double reach = scene_.bowl_radius_m - R;  // the cylinder is in reach beyond this radius
      // (In reach of the bounding sphere, then a bound from one support evaluation: most of the
      // particles in reach are not touching, and the full search takes dozens.)
      still_wall(scene_.has_cylinder && (reach <= 0.0 || x.x() * x.x() + x.y() * x.y() > reach * reach) &&
                     superquadric_cylinder_may_touch(shape_[p], x, rot_[p], R, scene_.bowl_radius_m, &factors_[p].bound),
                 [&] { return superquadric_cylinder_inner_contact(shape_[p], x, q_[p], scene_.bowl_radius_m, &factors_[p]); },
                 walls_.xi_cylinder_m[p], walls_.on_cylinder[p]);
      // Blade.
      std::uint8_t n_new = 0;
      if (scene_.has_blade) {
        try {
          const int found = blade_contacts_superquadric(
              scene_, pose, shape_[p],
              ShapeMotion{x, q_[p], kin.v_pred_m_s, kin.w_pred_rad_s, kin.v_half_m_s, kin.w_half_rad_s, R, m},
              blade_.of(old, p), blade_.count[old][p], blade_.of(nxt, p), blade_.hits_of(p), f, t, cc, &factors_[p]);
          n_new = static_cast<std::uint8_t>(found);
          blade_count += found;
        } catch (...) {
          too_many_blade_contacts = 1;
        }
      }
      blade_.count[nxt][p] = n_new;
      f_new_[p] = f;
      t_new_[p] = t;
    }
  }
  finish_particle_forces(WallTally{wall_count, blade_count, too_many_blade_contacts, max_wall_overlap});
}

double SuperquadricEngine::kick_phase() {
  auto& P = s_.particles;
  const double dt = scene_.dt_s, half = 0.5 * dt;
  double max_speed2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max_speed2)
  for (std::size_t p = 0; p < n_; ++p) {
    P.force_N[p] = f_new_[p];
    P.torque_N_m[p] = t_new_[p];
    P.v_m_s[p] += half * f_new_[p] / P.mass_kg[p];
    RotationState rs{q_[p], omega_body_[p]};
    rotation_kick(rs, P.inertia_kg_m2[p], t_new_[p], dt);
    omega_body_[p] = rs.omega_body_rad_s;
    P.omega_rad_s[p] = rs.q * rs.omega_body_rad_s;
    P.orientation[p] = Vec4(rs.q.w(), rs.q.x(), rs.q.y(), rs.q.z());
    max_speed2 = std::max(max_speed2, P.v_m_s[p].squaredNorm());
  }
  return max_speed2;
}

void SuperquadricEngine::merge_search_counters() {
  // Detection statistics of this step, merged in thread order (integer sums and a max).
  for (PaddedCounters& tc : thread_counters_) {
    counters_.shape.merge(tc.c);
    tc.c = ContactCounters{};
  }
}

}  // namespace wearstep::engine
