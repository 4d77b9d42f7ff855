// The half bowl's seam crossing (both engines): particles that left y >= 0 in this step's drift
// re-enter by the half turn about z, with everything that lives in their frame. The half turn is
// a rotation, so what lives in a body's own frame (a super-quadric's spin in its body frame, the
// warm starts of its contact searches) turns with the body and does not change.
#include <algorithm>
#include <utility>

#include "engine_parts.hpp"

namespace wearstep::engine {

void EngineBase::wrap_across_seam() {
  auto& P = s_.particles;
  wrapped_.resize(n_);
  std::fill(wrapped_.begin(), wrapped_.end(), std::uint8_t{0});
  const int cur = blade_.cur;
  for (std::size_t p = 0; p < n_; ++p) {
    if (!(P.x_m[p].y() < 0.0)) continue;
    wrapped_[p] = 1;
    // (The sphere engine's half-step velocities are in the packed record: the state's are
    // rewritten by the kick. The super-quadric engine turns its own in turn_own_records.)
    for (Vec3* v : {&P.x_m[p], &P.force_N[p], &P.torque_N_m[p], &x_at_build_[p], &walls_.xi_floor_m[p],
                    &walls_.xi_cylinder_m[p]})
      *v = half_turn(*v);
    Kinematics& k = kin_[p];
    k = Kinematics{P.x_m[p], k.radius_m, half_turn(k.v_pred_m_s), half_turn(k.w_pred_rad_s), half_turn(k.v_half_m_s),
                   half_turn(k.w_half_rad_s)};
    // Blade springs: the turned particle touches the turned triangle (blade frame).
    for (int c = 0; c < blade_.count[cur][p]; ++c) {
      BladeSlot& sl = blade_.of(cur, p)[c];
      sl.triangle = scene_.image_triangle[static_cast<std::size_t>(sl.triangle)];
      sl.normal_b = half_turn(sl.normal_b);
      sl.xi_b_m = half_turn(sl.xi_b_m);
    }
    turn_own_records(p);
  }
  // Pairs: a spring lives at particle a (it turns with a); the image flag flips when one of the
  // two crossed. Where a pair has both entries (with b, and with b's image), the two swap their
  // data instead, so the list stays sorted by (a, b, image) exactly as a fresh build sorts it.
  // Warm starts (in the bodies' frames) and certified gaps (a distance) move with their entry.
  PairList& L = pairs_.list;
  const std::size_t m = L.size();
  for (std::size_t k = 0; k < m; ++k) {
    const std::int32_t a = L.i[k], b = L.j[k];
    const bool wa = wrapped_[a] != 0, wb = wrapped_[b] != 0;
    if (!wa && !wb) continue;
    if (wa) pairs_.xi_m[k] = half_turn(pairs_.xi_m[k]);
    if (wa == wb) continue;
    if (k + 1 < m && L.i[k + 1] == a && L.j[k + 1] == b) {
      if (wa) pairs_.xi_m[k + 1] = half_turn(pairs_.xi_m[k + 1]);
      std::swap(pairs_.xi_m[k], pairs_.xi_m[k + 1]);
      std::swap(pairs_.touching[k], pairs_.touching[k + 1]);
      if (shapes_) {
        std::swap(pairs_.warm_start[k], pairs_.warm_start[k + 1]);
        std::swap(pairs_.warm_start_step[k], pairs_.warm_start_step[k + 1]);
        std::swap(pairs_.gap_m[k], pairs_.gap_m[k + 1]);
      }
      swap_own_pair_records(k, k + 1);
      ++k;
    } else {
      L.image[k] ^= 1;
    }
  }
}

}  // namespace wearstep::engine
