#include "wearstep/sim/half_bowl.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "wearstep/contact/neighbour_list.hpp"
#include "wearstep/core/error.hpp"

namespace wearstep {

HalfBowlReport convert_to_half_bowl(State& s, double bowl_radius_m) {
  ParticleArrays& P = s.particles;
  const std::size_t n = P.size();
  HalfBowlReport report;
  // The deepest overlap of the full state: the seam's mirrors may overlap no more than that.
  PairList list;
  build_pair_list(P.x_m, P.radius_m, 0.0, list);
  for (std::size_t k = 0; k < list.size(); ++k) {
    const double gap = (P.x_m[list.i[k]] - P.x_m[list.j[k]]).norm() - P.radius_m[list.i[k]] - P.radius_m[list.j[k]];
    report.overlap_limit_m = std::max(report.overlap_limit_m, -gap);
  }
  std::vector<std::uint8_t> keep(n, 0), moved(n, 0);
  for (std::size_t p = 0; p < n; ++p) keep[p] = P.x_m[p].y() >= 0.0 ? 1 : 0;
  report.dropped_other_half = n - static_cast<std::size_t>(std::count(keep.begin(), keep.end(), 1));
  // Mirrors across the seam: with the kept particles only, list the image pairs; drop the higher
  // index of each pair that overlaps too deeply (in index order: the result is deterministic).
  {
    std::vector<Vec3> x;
    std::vector<double> r;
    std::vector<std::size_t> from;
    for (std::size_t p = 0; p < n; ++p)
      if (keep[p]) {
        x.push_back(P.x_m[p]);
        r.push_back(P.radius_m[p]);
        from.push_back(p);
      }
    build_pair_list(x, r, 0.0, list, true);
    for (std::size_t k = 0; k < list.size(); ++k) {
      if (!list.image[k]) continue;
      const std::size_t a = from[list.i[k]], b = from[list.j[k]];
      if (moved[a] || moved[b]) continue;
      const double gap = (P.x_m[a] - half_turn(P.x_m[b])).norm() - P.radius_m[a] - P.radius_m[b];
      if (-gap > report.overlap_limit_m) {
        moved[b] = 1;
        ++report.moved_overlap;
      }
    }
  }
  // The particles that overlap a mirror keep their place in the count: they go to free sites
  // above the bed (a square lattice of spacing 1.1 d_max in the half disc), at rest, and fall
  // onto it in the first moments of the next window.
  if (report.moved_overlap > 0) {
    double z_top = 0.0, r_max = 0.0;
    for (std::size_t p = 0; p < n; ++p)
      if (keep[p]) {
        z_top = std::max(z_top, P.x_m[p].z());
        r_max = std::max(r_max, P.radius_m[p]);
      }
    const double spacing = 2.2 * r_max, reach = bowl_radius_m - 1.5 * r_max;
    std::vector<Vec3> sites;
    const long half = static_cast<long>(std::floor(reach / spacing));
    for (long layer = 0; sites.size() < report.moved_overlap; ++layer) {
      for (long iy = 1; iy <= half; ++iy)
        for (long ix = -half; ix <= half; ++ix) {
          const double sx = static_cast<double>(ix) * spacing, sy = static_cast<double>(iy) * spacing;
          if (std::hypot(sx, sy) <= reach) sites.emplace_back(sx, sy, z_top + 2.0 * r_max + static_cast<double>(layer) * spacing);
        }
      if (layer > 1000) throw Error("half bowl: no room above the bed for the particles moved off the seam");
    }
    std::size_t next = 0;
    for (std::size_t p = 0; p < n; ++p) {
      if (!moved[p]) continue;
      P.x_m[p] = sites[next++];
      P.v_m_s[p].setZero();
      P.omega_rad_s[p].setZero();
      P.force_N[p].setZero();
      P.torque_N_m[p].setZero();
    }
  }
  std::vector<std::int64_t> new_id(n, -1);
  std::size_t m = 0;
  for (std::size_t p = 0; p < n; ++p) {
    if (!keep[p]) continue;
    new_id[p] = static_cast<std::int64_t>(m);
    P.copy_row(m, p);
    P.id[m] = static_cast<std::int64_t>(m);
    ++m;
  }
  if (m == 0) throw Error("the half bowl would hold no particles");
  P.resize(m);
  report.kept = m;

  // Histories of kept particles; the renumbering keeps the order, so the lists stay sorted.
  const PairHistory& H = s.pair_history;
  PairHistory h2;
  for (std::size_t k = 0; k < H.size(); ++k) {
    const auto pa = static_cast<std::size_t>(H.id_a[k]), pb = static_cast<std::size_t>(H.id_b[k]);
    const std::int64_t a = new_id[pa], b = new_id[pb];
    if (a < 0 || b < 0 || moved[pa] || moved[pb]) continue;
    h2.id_a.push_back(a);
    h2.id_b.push_back(b);
    h2.xi_m.push_back(H.xi_m[k]);
    h2.warm_start.push_back(k < H.warm_start.size() ? H.warm_start[k] : Vec3::Zero());
    h2.warm_start_frame.push_back(k < H.warm_start_frame.size() ? H.warm_start_frame[k] : 0);
    h2.warm_start_step.push_back(k < H.warm_start_step.size() ? H.warm_start_step[k] : Vec3::Zero());
    h2.gap_m.push_back(k < H.gap_m.size() ? H.gap_m[k] : 0.0);
    h2.image.push_back(0);
  }
  s.pair_history = std::move(h2);
  const WallHistory& W = s.wall_history;
  WallHistory w2;
  for (std::size_t k = 0; k < W.size(); ++k) {
    const std::int64_t p = new_id[static_cast<std::size_t>(W.particle_id[k])];
    if (p < 0 || moved[static_cast<std::size_t>(W.particle_id[k])]) continue;
    w2.particle_id.push_back(p);
    w2.wall.push_back(W.wall[k]);
    w2.triangle.push_back(W.triangle[k]);
    w2.normal.push_back(W.normal[k]);
    w2.xi_m.push_back(W.xi_m[k]);
  }
  s.wall_history = std::move(w2);
  return report;
}

}  // namespace wearstep
