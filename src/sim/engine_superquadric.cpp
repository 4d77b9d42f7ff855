// The engine's super-quadric path: the same velocity-Verlet loop as for spheres, plus the
// orientation (rotation_drift / rotation_kick, physics/rotation.hpp) and shape contacts
// (contact/superquadric_contact.hpp). Forces are reduced in the same fixed order as for spheres,
// so results do not depend on the thread count.
//
// Angular velocity: the state holds it in the bowl frame (as for spheres); the integrator works
// with the body-frame value, converted at the start of each step. The conversion is part of
// every step, so a run split into invocations does exactly the same arithmetic.
#include <algorithm>
#include <cmath>

#include <omp.h>

#include "wearstep/core/error.hpp"
#include "wearstep/core/prefetch.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"
#include "wearstep/physics/rotation.hpp"
#include "wearstep/sim/engine.hpp"

namespace wearstep {

void Engine::compute_pair_forces_sq() {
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
      if (k + sq_prefetch_ahead < m) {
        const auto q = static_cast<std::size_t>(pairs_.j[k + sq_prefetch_ahead]);
        const char* line = reinterpret_cast<const char*>(&kin_[q]);
        prefetch_line(line);
        prefetch_line(line + 64);
        prefetch_line(&shape_[q]);
        prefetch_line(&rot_[q]);
        prefetch_line(reinterpret_cast<const char*>(&rot_[q]) + 64);
        prefetch_line(&motion_[q]);
      }
      const std::int32_t a = pairs_.i[k], b = pairs_.j[k];
      const Kinematics& ka = kin_[static_cast<std::size_t>(a)];
      const Kinematics& kb = kin_[static_cast<std::size_t>(b)];
      const Vec3 d = ka.x_m - kb.x_m;
      const double r_sum = ka.radius_m + kb.radius_m;  // bounding spheres
      // Warm starts are kept exactly while the bounding spheres overlap (touching or not: a
      // separating direction found last step usually proves separation again at once). Such
      // pairs are always in the neighbour list, so the warm starts depend on the trajectory
      // alone, not on when the list was rebuilt, and the checkpoint stores them all.
      if (!(d.squaredNorm() < r_sum * r_sum)) {
        if (pair_active_[k]) deactivate_pair(k);
        if (pair_gap_[k] != 0.0) pair_gap_[k] = 0.0;  // (written only when set: most pairs stay apart)
        if (pair_warm_[k].squaredNorm() != 0.0) pair_warm_[k].setZero();
        if (pair_warm_step_[k].squaredNorm() != 0.0) pair_warm_step_[k].setZero();
        continue;
      }
      // Certified gap: a separation g proven along some direction n shrinks by at most the
      // relative displacement plus each body's rotation angle times its bounding radius (no
      // point of a body moves further). While the gap outlasts that motion the pair cannot
      // touch, and the search is skipped (warm start kept as it is).
      if (pair_gap_[k] > 0.0) {
        const Motion& ma = motion_[static_cast<std::size_t>(a)];
        const Motion& mb = motion_[static_cast<std::size_t>(b)];
        const double motion =
            ((ma.drift_m - mb.drift_m).norm() + ka.radius_m * ma.turn_rad + kb.radius_m * mb.turn_rad) * (1.0 + 1e-9);
        if (pair_gap_[k] > motion) {
          pair_gap_[k] -= motion;
          continue;
        }
      }
      // A pair that touched at the last two steps starts where its normal is heading
      // (extrapolated_warm_start); the step is zero otherwise.
      const Vec3 last = pair_warm_[k];
      const Vec3 start = extrapolated_warm_start(last, pair_warm_step_[k]);
      const bool active = pair_active_[k] != 0;
      const ShapeContact c = superquadric_pair_contact(shape_[a], ka.x_m, rot_[a], shape_[b], kb.x_m, rot_[b], opts,
                                                       last.squaredNorm() > 0.0 ? &start : nullptr, &cc);
      pair_warm_[k] = c.warm_start;  // zero when the oriented boxes already separate them
      if (c.touching && active)
        pair_warm_step_[k] = warm_start_step(last, c.warm_start);
      else if (pair_warm_step_[k].squaredNorm() != 0.0)
        pair_warm_step_[k].setZero();  // (written only when set, as above)
      if (!c.touching) {
        // f < 0 at the reported direction proves a gap of -f (less a margin for rounding).
        pair_gap_[k] = std::max(0.0, -c.overlap_m * (1.0 - 1e-9) - 1e-12 * r_sum);
        deactivate_pair(k);
        continue;
      }
      pair_gap_[k] = 0.0;
      ++touching;
      max_overlap = std::max(max_overlap, c.overlap_m);
      // c.normal points from b towards a; the force acts at the midpoint of the deepest points.
      apply_pair_law(k, a, b, c.overlap_m, c.normal, c.point_m - ka.x_m, c.point_m - kb.x_m);
    }
  }
  counters_.pair_contacts += touching;
  counters_.max_overlap_particle_m = max_overlap;
}

void Engine::compute_particle_forces_sq(double angle_rad) {
  const BladePose pose = BladePose::at(angle_rad);
  const auto& P = s_.particles;
  const double dt = scene_.dt_s;
  const ContactLaw& wall = scene_.wall_law;
  const int old = cur_, nxt = 1 - cur_;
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
      auto apply_wall = [&](const ShapeContact& c, Vec3& xi) {
        const Vec3 arm = c.point_m - x;
        ContactInput in;
        in.overlap_m = c.overlap_m;
        in.normal = c.normal;
        in.v_rel_m_s = point_velocity(arm, kin.v_pred_m_s, kin.w_pred_rad_s);
        in.v_drift_m_s = point_velocity(arm, kin.v_m_s, kin.omega_rad_s);
        in.xi_m = xi;
        in.m_eff_kg = m;
        const ContactOutput out = linear_spring_dashpot(wall, in, dt);
        xi = out.xi_m;
        f += out.force_N;
        t += arm.cross(out.force_N);
      };
      // A still wall: the contact when the bounding sphere reaches it, else no spring.
      auto still_wall = [&](bool in_reach, auto&& contact, Vec3& xi, std::uint8_t& active) {
        active = 0;
        if (in_reach) {
          const ShapeContact c = contact();
          if (c.touching) {
            apply_wall(c, xi);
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
                 xi_floor_[p], floor_active_[p]);
      const double reach = scene_.bowl_radius_m - R;  // the cylinder is in reach beyond this radius
      // (In reach of the bounding sphere, then a bound from one support evaluation: most of the
      // particles in reach are not touching, and the full search takes dozens.)
      still_wall(scene_.has_cylinder && (reach <= 0.0 || x.x() * x.x() + x.y() * x.y() > reach * reach) &&
                     superquadric_cylinder_may_touch(shape_[p], x, rot_[p], R, scene_.bowl_radius_m),
                 [&] { return superquadric_cylinder_inner_contact(shape_[p], x, q_[p], scene_.bowl_radius_m); },
                 xi_cyl_[p], cyl_active_[p]);
      // Blade.
      std::uint8_t n_new = 0;
      if (scene_.has_blade) {
        try {
          const int found = blade_contacts_superquadric(
              scene_, pose, shape_[p], ShapeMotion{x, q_[p], kin.v_pred_m_s, kin.w_pred_rad_s, kin.v_m_s, kin.omega_rad_s, R, m},
              &slot_[old][p * max_blade_contacts_per_particle], slot_count_[old][p],
              &slot_[nxt][p * max_blade_contacts_per_particle], &hits_[p * max_blade_contacts_per_particle], f, t, cc);
          n_new = static_cast<std::uint8_t>(found);
          blade_count += found;
        } catch (...) {
          too_many_blade_contacts = 1;
        }
      }
      slot_count_[nxt][p] = n_new;
      f_new_[p] = f;
      t_new_[p] = t;
    }
  }
  finish_particle_forces(nxt, too_many_blade_contacts != 0, max_wall_overlap, wall_count, blade_count);
}

void Engine::step_superquadric(double blade_angle_after_rad) {
  auto& P = s_.particles;
  const double dt = scene_.dt_s, half = 0.5 * dt;
  double max_disp2 = 0.0;
  // Half kick and drift of position and orientation; predicted end-of-step velocities. The
  // particles go in twos through the rotation integrator (rotation_drift_2: the same results,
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
      rotation_drift_2(rs, I, T, dt);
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
  s_.blade.angle_rad = blade_angle_after_rad;
  if (4.0 * max_disp2 > scene_.skin_m * scene_.skin_m) rebuild_neighbours();
  compute_pair_forces_sq();
  compute_particle_forces_sq(blade_angle_after_rad);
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
  // Detection statistics of this step, merged in thread order (integer sums and a max).
  for (PaddedCounters& tc : thread_counters_) {
    counters_.shape.merge(tc.c);
    tc.c = ContactCounters{};
  }
  reduce_blade_tally();
  finish_step(max_speed2);
}

}  // namespace wearstep
