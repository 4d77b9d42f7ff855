#include "wearstep/sim/engine.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include "wearstep/core/error.hpp"
#include "wearstep/core/prefetch.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"
#include "wearstep/physics/rotation.hpp"

#include <omp.h>

namespace wearstep {

Engine::Engine(const Scene& scene, State& state) : scene_(scene), s_(state), n_(state.particles.size()) {
  const auto& P = s_.particles;
  for (std::size_t p = 0; p < n_; ++p) {
    if (P.id[p] != static_cast<std::int64_t>(p)) throw Error("particle ids must equal their index in this version");
  }
  xi_floor_.assign(n_, Vec3::Zero());
  xi_cyl_.assign(n_, Vec3::Zero());
  floor_active_.assign(n_, 0);
  cyl_active_.assign(n_, 0);
  for (int b = 0; b < 2; ++b) {
    slot_[b].assign(n_ * max_blade_contacts_per_particle, BladeSlot{-1, Vec3::Zero(), Vec3::Zero()});
    slot_count_[b].assign(n_, 0);
  }
  hits_.resize(n_ * max_blade_contacts_per_particle);
  sq_ = scene.superquadric;
  if (sq_) {
    f_new_.assign(n_, Vec3::Zero());
    t_new_.assign(n_, Vec3::Zero());
    shape_.resize(n_);
    q_.resize(n_);
    rot_.resize(n_);
    omega_body_.assign(n_, Vec3::Zero());
    motion_.assign(n_, Motion{Vec3::Zero(), 0.0});
    for (std::size_t p = 0; p < n_; ++p) {
      shape_[p] = particle_shape(P, p);
      // Pair and wall tests take the state's radius as the bounding radius.
      if (!(P.radius_m[p] >= superquadric_bounding_radius_m(shape_[p]) * (1.0 - 1e-12)))
        throw Error("particle " + std::to_string(p) + ": its radius_m is smaller than its super-quadric's bounding radius");
      q_[p] = particle_orientation(P, p);
      rot_[p] = q_[p].normalized().toRotationMatrix();
    }
    thread_counters_.resize(static_cast<std::size_t>(std::max(1, omp_get_max_threads())));
  }
  if (scene.half_bowl) {
    if (sq_) throw Error("the half bowl (bowl.symmetry = half) is implemented for spheres only");
    if (scene.has_blade && scene.image_triangle.size() != static_cast<std::size_t>(s_.blade.F.rows()))
      throw Error("half bowl: the scene has no triangle pairing for the blade");
    wrapped_.assign(n_, 0);
  }
  kin_.resize(n_);
  if (!sq_) sum_.resize(n_);

  rebuild_neighbours();
  // Pair histories: both lists are sorted by (a, b, image); walk them together.
  const auto& H = s_.pair_history;
  std::size_t k = 0;
  for (std::size_t h = 0; h < H.size(); ++h) {
    const auto a = static_cast<std::int32_t>(H.id_a[h]), b = static_cast<std::int32_t>(H.id_b[h]);
    const int img = h < H.image.size() ? H.image[h] : 0;
    if (img != 0 && !scene.half_bowl)
      throw Error("the checkpoint has a contact across the half bowl's seam, but bowl.symmetry is full");
    while (k < pairs_.size() && std::tuple(pairs_.i[k], pairs_.j[k], int{pairs_.image[k]}) < std::tuple(a, b, img)) ++k;
    if (k == pairs_.size() || pairs_.i[k] != a || pairs_.j[k] != b || pairs_.image[k] != img) {
      throw Error("contact history of particles " + std::to_string(a) + " and " + std::to_string(b) +
                  (img ? " (image)" : "") + " does not match particles in range: the checkpoint is inconsistent");
    }
    pair_xi_[k] = H.xi_m[h];
    if (sq_ && h < H.warm_start.size()) pair_warm_[k] = H.warm_start[h];
    if (sq_ && h < H.warm_step.size()) pair_warm_step_[k] = H.warm_step[h];
    if (sq_ && h < H.gap_m.size()) pair_gap_[k] = H.gap_m[h];
    // Super-quadric rows may be near pairs kept only for their warm start (no spring).
    pair_active_[k] = !sq_ || H.xi_m[h].squaredNorm() > 0.0 ? 1 : 0;
  }
  const auto& W = s_.wall_history;
  for (std::size_t h = 0; h < W.size(); ++h) {
    const auto p = static_cast<std::size_t>(W.particle_id[h]);
    if (p >= n_) throw Error("wall contact history names particle " + std::to_string(p) + " which does not exist");
    switch (static_cast<WallKind>(W.wall[h])) {
      case WallKind::floor: xi_floor_[p] = W.xi_m[h]; floor_active_[p] = 1; break;
      case WallKind::cylinder: xi_cyl_[p] = W.xi_m[h]; cyl_active_[p] = 1; break;
      case WallKind::blade: {
        auto& cnt = slot_count_[cur_][p];
        if (cnt >= max_blade_contacts_per_particle) throw Error("too many blade contacts stored for one particle");
        slot_[cur_][p * max_blade_contacts_per_particle + cnt] = BladeSlot{W.triangle[h], W.normal[h], W.xi_m[h]};
        ++cnt;
        break;
      }
      default: throw Error("unknown wall kind in contact history");
    }
  }
}

void Engine::rebuild_neighbours() {
  // Keep the tangential springs of pairs that stay in the list (both lists sorted by (i, j)).
  // The previous list and its data move to the spare buffers (no copy, no allocation once the
  // buffers have grown to the list's size).
  PairList& old = spare_pairs_;
  std::vector<Vec3>& old_xi = spare_xi_;
  std::vector<std::uint8_t>& old_active = spare_active_;
  std::vector<Vec3>& old_warm = spare_warm_;
  std::vector<Vec3>& old_warm_step = spare_warm_step_;
  std::vector<double>& old_gap = spare_gap_;
  std::swap(old, pairs_);
  std::swap(old_xi, pair_xi_);
  std::swap(old_active, pair_active_);
  std::swap(old_warm, pair_warm_);
  std::swap(old_warm_step, pair_warm_step_);
  std::swap(old_gap, pair_gap_);
  build_pair_list(s_.particles.x_m, s_.particles.radius_m, scene_.skin_m, pairs_, scene_.half_bowl);
  const std::size_t m = pairs_.size();
  pair_xi_.assign(m, Vec3::Zero());
  // Warm starts and certified gaps: super-quadrics only (spheres keep them empty).
  pair_warm_.assign(sq_ ? m : 0, Vec3::Zero());
  pair_warm_step_.assign(sq_ ? m : 0, Vec3::Zero());
  pair_gap_.assign(sq_ ? m : 0, 0.0);
  pair_active_.assign(m, 0);
  std::size_t o = 0;
  const auto check_dropped = [&](std::size_t e) {
    if (old_active[e]) throw Error("a touching particle pair left the neighbour list: skin too small or time step too large");
  };
  const auto key = [](const PairList& l, std::size_t e) { return std::tuple(l.i[e], l.j[e], l.image[e]); };
  for (std::size_t k = 0; k < m && o < old.size(); ++k) {
    while (o < old.size() && key(old, o) < key(pairs_, k)) {
      check_dropped(o);
      ++o;
    }
    if (o < old.size() && key(old, o) == key(pairs_, k)) {
      pair_xi_[k] = old_xi[o];
      if (sq_) {
        pair_warm_[k] = old_warm[o];
        pair_warm_step_[k] = old_warm_step[o];
        pair_gap_[k] = old_gap[o];
      }
      pair_active_[k] = old_active[o];
      ++o;
    }
  }
  for (; o < old.size(); ++o) check_dropped(o);  // old pairs past the new list's last one
  if (sq_) {
    build_pair_incidence(pairs_, n_, incidence_);
    // Contributions are written before they are read (touching pairs only): size them only.
    contribution_.resize(2 * m);
    contribution_on_.assign(2 * m, 0);
  }
  const auto& P = s_.particles;
  pair_dashpots_.resize(m);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < m; ++k) {
    const double ma = P.mass_kg[pairs_.i[k]], mb = P.mass_kg[pairs_.j[k]];
    pair_dashpots_[k] = dashpots(scene_.particle_law, ma * mb / (ma + mb));
  }
  if (!sq_) plan_sphere_ranges();
  x_at_build_ = s_.particles.x_m;
  ++counters_.neighbour_rebuilds;
}

void Engine::plan_sphere_ranges() {
  const std::size_t m = pairs_.size();
  if (m >= (std::size_t{1} << 31) - 1) throw Error("too many particle pairs in the neighbour list (over 2^31)");
  // One range per thread, cut where the work is shared evenly. The cuts only decide who
  // computes what: every contribution and every sum is the same for any cuts. The work model:
  // the list pairs, plus a few pairs' worth per particle for the walls.
  const auto n_ranges = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  constexpr std::int64_t per_particle = 2;
  const auto work = [&](std::size_t p) {
    return static_cast<double>(std::int64_t{pairs_.first[p]} + per_particle * static_cast<std::int64_t>(p));
  };
  // The model misses what varies along the particle order (touching pairs cost more than
  // pairs apart, the blade sits at the bottom of the bed, a core may be slower): weigh each of
  // the last cut's ranges by the walk time it took per unit of modelled work since then. The
  // bed moves little between rebuilds, so the last ranges' rates fit the next ones.
  std::swap(prev_range_start_, range_start_);
  const bool timed = prev_range_start_.size() == n_ranges + 1 && range_clock_.size() == n_ranges &&
                     std::all_of(range_clock_.begin(), range_clock_.end(), [](const RangeClock& c) { return c.walk_s > 0.0; });
  if (!timed) prev_range_start_ = {0, n_};  // one range at rate 1: the model alone
  const std::size_t n_prev = prev_range_start_.size() - 1;
  range_rate_.assign(n_prev, 1.0);
  for (std::size_t r = 0; timed && r < n_prev; ++r)
    if (range_work_[r] > 0.0) range_rate_[r] = range_clock_[r].walk_s / range_work_[r];
  // Weighted work of the particles below p (p non-decreasing over the calls).
  std::size_t r_prev = 0;
  double below = 0.0;  // weighted work of the previous ranges before r_prev
  const auto cost = [&](std::size_t p) {
    while (r_prev + 1 < n_prev && p >= prev_range_start_[r_prev + 1]) {
      below += range_rate_[r_prev] * (work(prev_range_start_[r_prev + 1]) - work(prev_range_start_[r_prev]));
      ++r_prev;
    }
    return below + range_rate_[r_prev] * (work(p) - work(prev_range_start_[r_prev]));
  };
  const double total = cost(n_);
  r_prev = 0;
  below = 0.0;
  range_start_.assign(n_ranges + 1, n_);
  range_start_[0] = 0;
  std::size_t p = 0;
  for (std::size_t r = 1; r < n_ranges; ++r) {
    const double target = total * static_cast<double>(r) / static_cast<double>(n_ranges);
    while (p < n_ && cost(p) < target) ++p;
    range_start_[r] = p;
  }
  range_work_.resize(n_ranges);
  for (std::size_t r = 0; r < n_ranges; ++r) range_work_[r] = work(range_start_[r + 1]) - work(range_start_[r]);
  range_clock_.assign(n_ranges, RangeClock{});
  range_hits_.resize(n_ranges);
  for (auto& hits : range_hits_) hits.reserve(n_);  // (once: the walk then never allocates)
  crossing_.clear();
  cross_first_.assign(n_ranges + 1, 0);
  std::size_t r_i = 0;  // range of pairs_.i[k] (non-decreasing in k)
  for (std::size_t k = 0; k < m; ++k) {
    const auto a = static_cast<std::size_t>(pairs_.i[k]), b = static_cast<std::size_t>(pairs_.j[k]);
    while (a >= range_start_[r_i + 1]) ++r_i;
    if (b >= range_start_[r_i + 1]) {
      crossing_.push_back(static_cast<std::int32_t>(k));
      ++cross_first_[r_i + 1];
    }
  }
  for (std::size_t r = 0; r < n_ranges; ++r) cross_first_[r + 1] += cross_first_[r];
  cross_parts_.resize(crossing_.size());
}

inline void Engine::sphere_accelerations(std::size_t p, const Vec3& f, const Vec3& t, Vec3& a, Vec3& alpha) const {
  // One division per body quantity, not one per component (divisions are the slowest
  // arithmetic of the kick and drift).
  const auto& P = s_.particles;
  a = f * (1.0 / P.mass_kg[p]);
  alpha = t * (1.0 / P.inertia_kg_m2[p].x());
}

inline Vec3 Engine::sphere_drift(std::size_t p, const Vec3& a, const Vec3& alpha, const Vec3& v, const Vec3& w,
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

double Engine::compute_forces(double angle_rad) {
  return scene_.half_bowl ? compute_forces_impl<true>(angle_rad) : compute_forces_impl<false>(angle_rad);
}

// Seam: the half bowl's image pairs exist (a separate instance, so the full bowl's loop carries
// no test of the image flag).
template <bool Seam>
inline bool Engine::evaluate_pair(std::size_t k, std::size_t a, PairEval& ev) {
  const std::int32_t b = pairs_.j[k];
  const Kinematics& A = kin_[a];
  const Kinematics& B = kin_[static_cast<std::size_t>(b)];
  const bool image = Seam && pairs_.image[k] != 0;
  Vec3 d;
  if constexpr (Seam)
    d = A.x_m - (image ? half_turn(B.x_m) : B.x_m);
  else
    d = A.x_m - B.x_m;
  const double r_sum = A.radius_m + B.radius_m;
  const double dist2 = d.squaredNorm();
  if (dist2 >= r_sum * r_sum || dist2 == 0.0) {
    if (pair_active_[k]) drop_spring(k);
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
      const ContactOutput out =
          pair_law(k, overlap, n, arm_a, arm_b, A.v_pred_m_s, A.w_pred_rad_s, A.v_m_s, A.omega_rad_s,
                   half_turn(B.v_pred_m_s), half_turn(B.w_pred_rad_s), half_turn(B.v_m_s), half_turn(B.omega_rad_s));
      ev.on_a = Contribution{out.force_N, arm_a.cross(out.force_N)};
      ev.b_gets = a != static_cast<std::size_t>(b);
      const Vec3 reaction = -out.force_N;
      ev.on_b = ev.b_gets ? Contribution{half_turn(reaction), half_turn(arm_b.cross(reaction))}
                          : Contribution{Vec3::Zero(), Vec3::Zero()};
      return true;
    }
  }
  const ContactOutput out = pair_law(k, overlap, n, arm_a, arm_b, A.v_pred_m_s, A.w_pred_rad_s, A.v_m_s, A.omega_rad_s,
                                     B.v_pred_m_s, B.w_pred_rad_s, B.v_m_s, B.omega_rad_s);
  ev.on_a = Contribution{out.force_N, arm_a.cross(out.force_N)};
  ev.on_b = Contribution{-out.force_N, arm_b.cross(Vec3(-out.force_N))};
  ev.b_gets = true;
  return true;
}

void Engine::wrap_across_seam() {
  auto& P = s_.particles;
  std::fill(wrapped_.begin(), wrapped_.end(), std::uint8_t{0});
  const int cur = cur_;
  for (std::size_t p = 0; p < n_; ++p) {
    if (!(P.x_m[p].y() < 0.0)) continue;
    wrapped_[p] = 1;
    // (The half-step velocities are in the packed record: the state's are rewritten by the kick.)
    for (Vec3* v : {&P.x_m[p], &P.force_N[p], &P.torque_N_m[p], &x_at_build_[p], &xi_floor_[p], &xi_cyl_[p]})
      *v = half_turn(*v);
    Kinematics& k = kin_[p];
    k = Kinematics{P.x_m[p], k.radius_m, half_turn(k.v_pred_m_s), half_turn(k.w_pred_rad_s), half_turn(k.v_m_s),
                   half_turn(k.omega_rad_s)};
    // Blade springs: the mirrored particle touches the mirrored triangle (blade frame).
    for (int c = 0; c < slot_count_[cur][p]; ++c) {
      BladeSlot& sl = slot_[cur][p * max_blade_contacts_per_particle + c];
      sl.triangle = scene_.image_triangle[static_cast<std::size_t>(sl.triangle)];
      sl.normal_b = half_turn(sl.normal_b);
      sl.xi_b_m = half_turn(sl.xi_b_m);
    }
  }
  // Pairs: a spring lives at particle a (it turns with a); the image flag flips when one of the
  // two crossed. Where a pair has both entries (with b, and with b's image), the two swap their
  // data instead, so the list stays sorted by (a, b, image) exactly as a fresh build sorts it.
  const std::size_t m = pairs_.size();
  for (std::size_t k = 0; k < m; ++k) {
    const std::int32_t a = pairs_.i[k], b = pairs_.j[k];
    const bool wa = wrapped_[a] != 0, wb = wrapped_[b] != 0;
    if (!wa && !wb) continue;
    if (wa) pair_xi_[k] = half_turn(pair_xi_[k]);
    if (wa == wb) continue;
    if (k + 1 < m && pairs_.i[k + 1] == a && pairs_.j[k + 1] == b) {
      if (wa) pair_xi_[k + 1] = half_turn(pair_xi_[k + 1]);
      std::swap(pair_xi_[k], pair_xi_[k + 1]);
      std::swap(pair_active_[k], pair_active_[k + 1]);
      // (Warm starts and gaps: super-quadrics only, and the half bowl is for spheres.)
      ++k;
    } else {
      pairs_.image[k] ^= 1;
    }
  }
}

template <bool Seam>
double Engine::compute_forces_impl(double angle_rad) {
  const BladePose pose = BladePose::at(angle_rad);
  auto& P = s_.particles;
  const double half = 0.5 * scene_.dt_s;
  double max_speed2 = 0.0;
  const int old = cur_, nxt = 1 - cur_;
  const std::size_t n_cross = crossing_.size();
  const int n_ranges = static_cast<int>(range_start_.size()) - 1;
  std::int64_t touching = 0, wall_count = 0, blade_count = 0;
  int too_many_blade_contacts = 0;
  double max_overlap = counters_.max_overlap_particle_m, max_wall_overlap = counters_.max_overlap_wall_m;
  double max_disp2 = 0.0;  // of the next step's drift (full bowl)
  // Each particle's force is gravity, then its pair parts in increasing partner index, then
  // floor, cylinder and blade: a fixed order whatever the thread count or the ranges. sum_[q]
  // starts at gravity (the drift) and takes the parts of the pairs (p, q), p < q, as they are
  // evaluated: first those from earlier ranges, then those of q's range in walk order, both in
  // increasing p. (The b side takes -F, and f + (-F) is f - F exactly.)
#pragma omp parallel reduction(+ : touching, wall_count, blade_count) \
    reduction(max : too_many_blade_contacts, max_overlap, max_wall_overlap, max_speed2, max_disp2)
  {
    // Pairs across ranges first, both parts kept.
#pragma omp for schedule(static)
    for (std::size_t c = 0; c < n_cross; ++c) {
      const auto k = static_cast<std::size_t>(crossing_[c]);
      PairEval ev;
      CrossParts& cp = cross_parts_[c];
      if (evaluate_pair<Seam>(k, static_cast<std::size_t>(pairs_.i[k]), ev)) {
        ++touching;
        max_overlap = std::max(max_overlap, ev.overlap_m);
        cp = CrossParts{ev.on_a, ev.on_b, true, ev.b_gets};
      } else {
        cp.touching = false;
        cp.b_gets = false;
      }
    }
    // (implicit barrier) Then each range in order; any team size walks all ranges.
    WallTally wt;
    wt.max_wall_overlap_m = max_wall_overlap;
    for (int r = omp_get_thread_num(); r < n_ranges; r += omp_get_num_threads()) {
      const std::size_t p_begin = range_start_[static_cast<std::size_t>(r)];
      const std::size_t p_end = range_start_[static_cast<std::size_t>(r) + 1];
      const double walk_start_s = omp_get_wtime();  // (for the next cut only)
      // The second particles' parts of the pairs from earlier ranges, in list order (for each
      // particle, increasing first particle).
      for (std::size_t c = 0; c < n_cross; ++c) {
        const CrossParts& cp = cross_parts_[c];
        if (!cp.b_gets) continue;
        const auto q = static_cast<std::size_t>(pairs_.j[static_cast<std::size_t>(crossing_[c])]);
        if (q < p_begin || q >= p_end) continue;
        sum_[q].force_N += cp.on_b.force_N;
        sum_[q].torque_N_m += cp.on_b.torque_N_m;
      }
      std::size_t c = cross_first_[static_cast<std::size_t>(r)];  // this range's next pair across
      std::vector<std::int32_t>& hits = range_hits_[static_cast<std::size_t>(r)];
      hits.clear();
      for (std::size_t p = p_begin; p < p_end; ++p) {
        // A partner's data is usually first needed here (partners above p have not been
        // visited): ask for the partners of a particle a few places ahead now, so the loads
        // overlap instead of stalling one by one. Prefetches change no result.
        if (p + prefetch_ahead < p_end) prefetch_partners(p + prefetch_ahead);
        // Gravity and the parts of the pairs (q, p), q < p, then p's own pairs (p, q) in list
        // order (increasing q).
        Vec3 f = sum_[p].force_N;
        Vec3 t = sum_[p].torque_N_m;
        const auto k_end = static_cast<std::size_t>(pairs_.first[p + 1]);
        for (auto k = static_cast<std::size_t>(pairs_.first[p]); k < k_end; ++k) {
          const auto q = static_cast<std::size_t>(pairs_.j[k]);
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
            const CrossParts& cp = cross_parts_[c++];
            if (cp.touching) {
              f += cp.on_a.force_N;
              t += cp.on_a.torque_N_m;
            }
          }
        }
        sphere_wall_forces(p, pose, old, nxt, f, t, wt);
        if (slot_count_[nxt][p] != 0) hits.push_back(static_cast<std::int32_t>(p));
        // The second half kick: nothing later in this walk reads p's velocity or force (pairs
        // read the packed kinematics of the drift), nor p's packed record.
        const Kinematics& kin = kin_[p];
        Vec3 a, alpha;
        sphere_accelerations(p, f, t, a, alpha);
        const Vec3 v = kin.v_m_s + half * a;
        const Vec3 w = kin.omega_rad_s + half * alpha;
        P.x_m[p] = kin.x_m;
        P.force_N[p] = f;
        P.torque_N_m[p] = t;
        P.v_m_s[p] = v;
        P.omega_rad_s[p] = w;
        max_speed2 = std::max(max_speed2, v.squaredNorm());
        // Full bowl: the next step's half kick and drift, now, while p's lines are at hand (the
        // half bowl's seam crossing needs the whole drift first).
        if constexpr (!Seam) sphere_drift(p, a, alpha, v, w, kin.x_m, kin.radius_m, max_disp2);
      }
      range_clock_[static_cast<std::size_t>(r)].walk_s += omp_get_wtime() - walk_start_s;
    }
    wall_count += wt.wall;
    blade_count += wt.blade;
    too_many_blade_contacts = std::max(too_many_blade_contacts, wt.too_many_blade_contacts);
    max_wall_overlap = std::max(max_wall_overlap, wt.max_wall_overlap_m);
  }
  counters_.pair_contacts += touching;
  counters_.max_overlap_particle_m = max_overlap;
  finish_particle_forces(nxt, too_many_blade_contacts != 0, max_wall_overlap, wall_count, blade_count);
  if constexpr (!Seam) {
    drifted_ = true;
    drifted_max_disp2_ = max_disp2;
  }
  return max_speed2;
}

inline void Engine::prefetch_partners(std::size_t p) const {
  const auto k_end = static_cast<std::size_t>(pairs_.first[p + 1]);
  for (auto k = static_cast<std::size_t>(pairs_.first[p]); k < k_end; ++k) {
    const char* line = reinterpret_cast<const char*>(&kin_[static_cast<std::size_t>(pairs_.j[k])]);
    prefetch_line(line);
    prefetch_line(line + 64);
    // The spring, the dashpots and the partner's force sum matter only if the pair touches:
    // guess from the last step.
    if (pair_active_[k]) {
      prefetch_line(&pair_xi_[k]);
      prefetch_line(&pair_dashpots_[k]);
      prefetch_line(&sum_[static_cast<std::size_t>(pairs_.j[k])]);
    }
  }
}

inline void Engine::sphere_wall_forces(std::size_t p, const BladePose& pose, int old, int nxt, Vec3& f, Vec3& t,
                                       WallTally& tally) {
  // p's own kinematics from its packed record (the same values as the state's arrays before the
  // kick, in the lines the walk already holds).
  const Kinematics& kin = kin_[p];
  const double dt = scene_.dt_s;
  const ContactLaw& wall = scene_.wall_law;
  const double r = kin.radius_m;
  const double m = s_.particles.mass_kg[p];
  const Vec3& x = kin.x_m;
  // Still walls: floor and cylinder.
  auto apply_wall = [&](double overlap, const Vec3& n, Vec3& xi) {
    const ContactPoint cp = sphere_contact_point(r, overlap, n, kin.v_pred_m_s, kin.w_pred_rad_s);
    ContactInput in;
    in.overlap_m = overlap;
    in.normal = n;
    in.v_rel_m_s = cp.velocity;
    in.v_drift_m_s = point_velocity(cp.arm, kin.v_m_s, kin.omega_rad_s);
    in.xi_m = xi;
    in.m_eff_kg = m;
    const ContactOutput out = linear_spring_dashpot(wall, in, dt);
    xi = out.xi_m;
    f += out.force_N;
    t += cp.arm.cross(out.force_N);
  };
  // Floor z = 0.
  if (scene_.has_floor && x.z() < r) {
    apply_wall(r - x.z(), Vec3::UnitZ(), xi_floor_[p]);
    tally.max_wall_overlap_m = std::max(tally.max_wall_overlap_m, r - x.z());
    floor_active_[p] = 1;
    ++tally.wall;
  } else if (floor_active_[p]) {  // (written only when set: most particles are off the floor)
    floor_active_[p] = 0;
    xi_floor_[p].setZero();
  }
  // Cylinder wall: contact when the particle reaches past the bowl radius.
  // Cheap squared test first; hypot only for the particles near the wall.
  const double inner = scene_.bowl_radius_m - r;
  const bool near_wall = inner <= 0.0 || x.x() * x.x() + x.y() * x.y() > 0.999 * inner * inner;
  const double rho = near_wall ? std::hypot(x.x(), x.y()) : 0.0;
  if (scene_.has_cylinder && near_wall && rho + r > scene_.bowl_radius_m && rho > 0.0) {
    const Vec3 n(-x.x() / rho, -x.y() / rho, 0.0);
    apply_wall(rho + r - scene_.bowl_radius_m, n, xi_cyl_[p]);
    tally.max_wall_overlap_m = std::max(tally.max_wall_overlap_m, rho + r - scene_.bowl_radius_m);
    cyl_active_[p] = 1;
    ++tally.wall;
  } else if (cyl_active_[p]) {
    cyl_active_[p] = 0;
    xi_cyl_[p].setZero();
  }
  // Blade, found in its own frame.
  std::uint8_t n_new = 0;
  // (The box test first, here: most particles are nowhere near the blade.)
  if (scene_.has_blade && scene_.blade->may_touch(rotate_z(x, pose.cos, -pose.sin), r)) {
    try {
      const int found = blade_contacts(scene_, pose, SphereMotion{x, kin.v_pred_m_s, kin.w_pred_rad_s, kin.v_m_s, kin.omega_rad_s, r, m},
                                       &slot_[old][p * max_blade_contacts_per_particle], slot_count_[old][p],
                                       &slot_[nxt][p * max_blade_contacts_per_particle],
                                       &hits_[p * max_blade_contacts_per_particle], f, t);
      n_new = static_cast<std::uint8_t>(found);
      tally.blade += found;
    } catch (...) {
      // Exceptions must not leave an OpenMP region: flag it and throw after the loop.
      tally.too_many_blade_contacts = 1;
    }
  }
  slot_count_[nxt][p] = n_new;
}

void Engine::gather_pair_forces(std::size_t p, Vec3& f, Vec3& t) const {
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

void Engine::finish_particle_forces(int nxt, bool too_many_blade_contacts, double max_wall_overlap_m,
                                    std::int64_t wall_count, std::int64_t blade_count) {
  cur_ = nxt;
  if (too_many_blade_contacts) {
    throw Error("a particle touches the blade at more than " + std::to_string(max_blade_contacts_per_particle) +
                " places at once: the blade mesh is folded or the particle squeezed into it");
  }
  counters_.max_overlap_wall_m = max_wall_overlap_m;
  counters_.wall_contacts += wall_count + blade_count;
  counters_.blade_contacts += blade_count;
}

void Engine::reduce_blade_tally() {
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
    const int cnt = slot_count_[cur_][p];
    for (int c = 0; c < cnt; ++c) {
      const BladeHit& h = hits_[p * max_blade_contacts_per_particle + c];
      add(h.triangle, h);
      // Half bowl: the unsimulated half's mirror contact, on the mirrored triangle.
      if (scene_.half_bowl) add(scene_.image_triangle[static_cast<std::size_t>(h.triangle)], h);
      torque += h.torque_z_N_m;
      counters_.max_overlap_blade_m = std::max(counters_.max_overlap_blade_m, h.overlap_m);
    }
  };
  if (sq_) {
    for (std::size_t p = 0; p < n_; ++p) add_particle(p);
  } else {
    // Spheres: the walk listed the particles touching the blade, range by range, each list in
    // walk order: the ranges in order give increasing particle order, as the scan above.
    for (const auto& hits : range_hits_)
      for (const std::int32_t p : hits) add_particle(static_cast<std::size_t>(p));
  }
  // Half bowl: the mirror half turns the blade with the same torque.
  blade_torque_N_m_ = scene_.half_bowl ? 2.0 * torque : torque;
}

void Engine::step(double blade_angle_after_rad) {
  if (sq_) {
    step_superquadric(blade_angle_after_rad);
    return;
  }
  auto& P = s_.particles;
  double max_disp2 = 0.0;
  const bool seam = scene_.half_bowl;
  int crossed = 0;
  if (drifted_) {
    // The last walk already drifted every particle into its packed record (full bowl only).
    max_disp2 = drifted_max_disp2_;
    drifted_ = false;
    if (4.0 * max_disp2 > scene_.skin_m * scene_.skin_m) {
      // The list is built from the state's positions: give it the drifted ones now (the walk
      // writes the same values again).
#pragma omp parallel for schedule(static)
      for (std::size_t p = 0; p < n_; ++p) P.x_m[p] = kin_[p].x_m;
    }
  } else {
#pragma omp parallel for schedule(static) reduction(max : max_disp2, crossed)
    for (std::size_t p = 0; p < n_; ++p) {
      Vec3 a, alpha;
      sphere_accelerations(p, P.force_N[p], P.torque_N_m[p], a, alpha);
      P.x_m[p] = sphere_drift(p, a, alpha, P.v_m_s[p], P.omega_rad_s[p], P.x_m[p], P.radius_m[p], max_disp2);
      if (seam && P.x_m[p].y() < 0.0) crossed = 1;
    }
  }
  if (crossed) wrap_across_seam();
  s_.blade.angle_rad = blade_angle_after_rad;
  if (4.0 * max_disp2 > scene_.skin_m * scene_.skin_m) rebuild_neighbours();
  // Forces and, particle by particle, the second half kick.
  const double max_speed2 = compute_forces(blade_angle_after_rad);
  reduce_blade_tally();
  finish_step(max_speed2);
}

void Engine::finish_step(double max_speed2) {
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

void Engine::store_histories() const {
  PairHistory& H = s_.pair_history;
  H = PairHistory{};
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const Vec3 warm = sq_ ? pair_warm_[k] : Vec3::Zero();
    if (!pair_active_[k] && warm.squaredNorm() == 0.0) continue;
    H.id_a.push_back(pairs_.i[k]);
    H.id_b.push_back(pairs_.j[k]);
    H.xi_m.push_back(pair_xi_[k]);
    H.warm_start.push_back(warm);
    H.warm_step.push_back(sq_ ? pair_warm_step_[k] : Vec3::Zero());
    H.gap_m.push_back(sq_ ? pair_gap_[k] : 0.0);
    H.image.push_back(pairs_.image[k]);
  }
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
    if (floor_active_[p]) add(p, WallKind::floor, -1, Vec3::UnitZ(), xi_floor_[p]);
    if (cyl_active_[p]) {
      const Vec3& x = s_.particles.x_m[p];
      const double rho = std::hypot(x.x(), x.y());
      add(p, WallKind::cylinder, -1, Vec3(-x.x() / rho, -x.y() / rho, 0.0), xi_cyl_[p]);
    }
    for (int c = 0; c < slot_count_[cur_][p]; ++c) {
      const BladeSlot& sl = slot_[cur_][p * max_blade_contacts_per_particle + c];
      add(p, WallKind::blade, sl.triangle, sl.normal_b, sl.xi_b_m);
    }
  }
}

}  // namespace wearstep
