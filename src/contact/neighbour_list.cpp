#include "wearstep/contact/neighbour_list.hpp"

#include <algorithm>
#include <cmath>

#include "wearstep/core/error.hpp"

namespace wearstep {

void build_pair_list(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double margin_m,
                     PairList& out) {
  const std::size_t n = x_m.size();
  out.i.clear();
  out.j.clear();
  if (n < 2) return;
  Vec3 lo = x_m[0], hi = x_m[0];
  double r_max = 0.0;
  for (std::size_t p = 0; p < n; ++p) {
    if (!x_m[p].allFinite()) throw Error("particle " + std::to_string(p) + " has a non-finite position");
    lo = lo.cwiseMin(x_m[p]);
    hi = hi.cwiseMax(x_m[p]);
    r_max = std::max(r_max, radius_m[p]);
  }
  // Cells at least as wide as the largest interaction range: neighbours lie in the 27 cells around.
  const double cell = std::max(2.0 * r_max + margin_m, 1e-12);
  long dims[3];
  for (int a = 0; a < 3; ++a) {
    dims[a] = std::max<long>(1, static_cast<long>(std::floor((hi[a] - lo[a]) / cell)) + 1);
  }
  // Keep the grid bounded for very sparse systems: coarser cells are still correct.
  double cell_eff = cell;
  while (static_cast<double>(dims[0]) * dims[1] * dims[2] > 8.0 * static_cast<double>(n) + 64.0) {
    cell_eff *= 1.5;
    for (int a = 0; a < 3; ++a) dims[a] = std::max<long>(1, static_cast<long>(std::floor((hi[a] - lo[a]) / cell_eff)) + 1);
  }
  const long n_cells = dims[0] * dims[1] * dims[2];
  std::vector<std::int32_t>& cell_of = out.cell_of;
  std::vector<std::int32_t>& cell_start = out.cell_start;
  cell_of.resize(n);
  cell_start.assign(n_cells + 1, 0);
  auto coord = [&](const Vec3& x, int a) {
    return std::min<long>(dims[a] - 1, static_cast<long>((x[a] - lo[a]) / cell_eff));
  };
  for (std::size_t p = 0; p < n; ++p) {
    const long c = (coord(x_m[p], 2) * dims[1] + coord(x_m[p], 1)) * dims[0] + coord(x_m[p], 0);
    cell_of[p] = static_cast<std::int32_t>(c);
    ++cell_start[c + 1];
  }
  for (long c = 0; c < n_cells; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<std::int32_t>& cell_particles = out.cell_particles;
  cell_particles.resize(n);
  // Fill from the back of each cell (cell_start[c + 1] counts down to cell_start[c]), walking
  // particles backwards so each cell still lists its particles in increasing index.
  {
    std::vector<std::int32_t>& fill = out.count;
    fill.assign(cell_start.begin() + 1, cell_start.end());
    for (std::size_t p = n; p-- > 0;) cell_particles[--fill[cell_of[p]]] = static_cast<std::int32_t>(p);
  }

  // Two passes over particles (count, then fill) so the parallel build writes disjoint slices.
  std::vector<std::int32_t>& count = out.count;
  count.assign(n + 1, 0);
  auto visit = [&](std::size_t p, auto&& emit) {
    const Vec3& xp = x_m[p];
    const long cx = coord(xp, 0), cy = coord(xp, 1), cz = coord(xp, 2);
    for (long z = std::max(0L, cz - 1); z <= std::min(dims[2] - 1, cz + 1); ++z)
      for (long y = std::max(0L, cy - 1); y <= std::min(dims[1] - 1, cy + 1); ++y)
        for (long x = std::max(0L, cx - 1); x <= std::min(dims[0] - 1, cx + 1); ++x) {
          const long c = (z * dims[1] + y) * dims[0] + x;
          for (std::int32_t e = cell_start[c]; e < cell_start[c + 1]; ++e) {
            const std::int32_t q = cell_particles[e];
            if (q <= static_cast<std::int32_t>(p)) continue;
            const double reach = radius_m[p] + radius_m[q] + margin_m;
            if ((x_m[q] - xp).squaredNorm() < reach * reach) emit(q);
          }
        }
  };
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t p = 0; p < n; ++p) {
    std::int32_t k = 0;
    visit(p, [&](std::int32_t) { ++k; });
    count[p + 1] = k;
  }
  for (std::size_t p = 0; p < n; ++p) count[p + 1] += count[p];
  out.i.resize(count[n]);
  out.j.resize(count[n]);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t p = 0; p < n; ++p) {
    std::int32_t k = count[p];
    visit(p, [&](std::int32_t q) {
      out.i[k] = static_cast<std::int32_t>(p);
      out.j[k] = q;
      ++k;
    });
    std::sort(out.j.begin() + count[p], out.j.begin() + count[p + 1]);
  }
}

void build_pair_incidence(const PairList& pairs, std::size_t n_particles, PairIncidence& out) {
  out.start.assign(n_particles + 1, 0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ++out.start[pairs.i[k] + 1];
    ++out.start[pairs.j[k] + 1];
  }
  for (std::size_t p = 0; p < n_particles; ++p) out.start[p + 1] += out.start[p];
  out.slot_i.resize(pairs.size());
  out.slot_j.resize(pairs.size());
  std::vector<std::int32_t> fill(out.start.begin(), out.start.end() - 1);
  // Pairs are sorted by (i, j): walking them in order appends each particle's partners in
  // increasing index (partners below p come from earlier pairs (a, p), a < p).
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::int32_t a = pairs.i[k], b = pairs.j[k];
    out.slot_i[k] = fill[a]++;
    out.slot_j[k] = fill[b]++;
  }
}

}  // namespace wearstep
