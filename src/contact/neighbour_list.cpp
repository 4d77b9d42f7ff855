#include "wearstep/contact/neighbour_list.hpp"

#include <algorithm>
#include <cmath>

#include "wearstep/core/error.hpp"

#include <omp.h>

namespace wearstep {

void build_pair_list(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double margin_m,
                     PairList& out, bool half_bowl) {
  const std::size_t n = x_m.size();
  out.i.clear();
  out.j.clear();
  out.image.clear();
  out.first.assign(n + 1, 0);
  if (n < 2 && !half_bowl) return;
  if (n == 0) return;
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
  // Half bowl: the images of the particles near the seam join the grid as ghosts n, n + 1, ...
  // (ghost_of names the particle). A pair with an image needs both near the seam, so the ghosts
  // of particles further than the largest reach from it are never needed.
  std::vector<Vec3> ghost_x;
  std::vector<std::int32_t> ghost_of;
  if (half_bowl) {
    // Particles not yet turned back into y >= 0 (a placement's jitter) widen the band.
    const double band = cell + std::max(0.0, -lo.y());
    for (std::size_t p = 0; p < n; ++p) {
      if (x_m[p].y() < band) {
        ghost_x.push_back(half_turn(x_m[p]));
        ghost_of.push_back(static_cast<std::int32_t>(p));
      }
    }
    for (const Vec3& g : ghost_x) {
      lo = lo.cwiseMin(g);
      hi = hi.cwiseMax(g);
    }
  }
  const std::size_t n_all = n + ghost_x.size();
  auto point = [&](std::size_t e) -> const Vec3& { return e < n ? x_m[e] : ghost_x[e - n]; };
  long dims[3];
  for (int a = 0; a < 3; ++a) {
    dims[a] = std::max<long>(1, static_cast<long>(std::floor((hi[a] - lo[a]) / cell)) + 1);
  }
  // Keep the grid bounded for very sparse systems: coarser cells are still correct.
  double cell_eff = cell;
  while (static_cast<double>(dims[0]) * dims[1] * dims[2] > 8.0 * static_cast<double>(n_all) + 64.0) {
    cell_eff *= 1.5;
    for (int a = 0; a < 3; ++a) dims[a] = std::max<long>(1, static_cast<long>(std::floor((hi[a] - lo[a]) / cell_eff)) + 1);
  }
  const long n_cells = dims[0] * dims[1] * dims[2];
  std::vector<std::int32_t>& cell_of = out.cell_of;
  std::vector<std::int32_t>& cell_start = out.cell_start;
  cell_of.resize(n_all);
  cell_start.assign(n_cells + 1, 0);
  auto coord = [&](const Vec3& x, int a) {
    return std::min<long>(dims[a] - 1, static_cast<long>((x[a] - lo[a]) / cell_eff));
  };
  for (std::size_t p = 0; p < n_all; ++p) {
    const Vec3& xp = point(p);
    const long c = (coord(xp, 2) * dims[1] + coord(xp, 1)) * dims[0] + coord(xp, 0);
    cell_of[p] = static_cast<std::int32_t>(c);
    ++cell_start[c + 1];
  }
  for (long c = 0; c < n_cells; ++c) cell_start[c + 1] += cell_start[c];
  // The entries in cell order, packed: position, radius and the key a partner would have
  // (2 q + image; the real particles' keys also order them against p: q > p wanted). The order
  // within a cell does not matter (each particle's keys are sorted at the end).
  std::vector<CellEntry>& packed = out.packed;
  packed.resize(n_all);
  {
    std::vector<std::int32_t>& fill = out.count;
    fill.assign(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t e = 0; e < n_all; ++e) {
      const bool ghost = e >= n;
      const std::size_t q = ghost ? static_cast<std::size_t>(ghost_of[e - n]) : e;
      packed[static_cast<std::size_t>(fill[cell_of[e]]++)] =
          CellEntry{point(e), radius_m[q], static_cast<std::int32_t>(2 * q + (ghost ? 1 : 0))};
    }
  }

  // Each particle p takes the keys of its partners: real particles q > p and images of q >= p
  // (p with its own image too), i.e. key > 2 p, within reach. The three cells of a row in x are
  // one contiguous run of `packed`, tested without a branch on the outcome.
  std::vector<std::int32_t>& count = out.first;  // per particle, then (prefix sums) first pair
  const auto visit = [&](std::size_t p, std::vector<std::int32_t>& keys, std::size_t at) -> std::size_t {
    const Vec3& xp = x_m[p];
    const double r_p = radius_m[p];
    const auto key_p = static_cast<std::int32_t>(2 * p);
    const long cx = coord(xp, 0), cy = coord(xp, 1), cz = coord(xp, 2);
    const long x0 = std::max(0L, cx - 1), x1 = std::min(dims[0] - 1, cx + 1);
    for (long z = std::max(0L, cz - 1); z <= std::min(dims[2] - 1, cz + 1); ++z)
      for (long y = std::max(0L, cy - 1); y <= std::min(dims[1] - 1, cy + 1); ++y) {
        const long row = (z * dims[1] + y) * dims[0];
        const std::int32_t e0 = cell_start[row + x0], e1 = cell_start[row + x1 + 1];
        if (keys.size() < at + static_cast<std::size_t>(e1 - e0)) keys.resize(2 * (at + static_cast<std::size_t>(e1 - e0)) + 64);
        std::int32_t* out_keys = keys.data();
        for (std::int32_t e = e0; e < e1; ++e) {
          const CellEntry& c = packed[static_cast<std::size_t>(e)];
          const double reach = r_p + c.radius_m + margin_m;
          const bool hit = c.key > key_p && (c.x_m - xp).squaredNorm() < reach * reach;
          out_keys[at] = c.key;
          at += hit ? 1 : 0;
        }
      }
    return at;
  };
  // One pass over the particles: each thread walks a contiguous block in order and keeps the
  // keys it finds in its own buffer (reused across rebuilds); the blocks are then copied into
  // place and each particle's keys sorted.
  if (n >= (std::size_t{1} << 30)) throw Error("build_pair_list: too many particles");
  const int n_threads = std::max(1, omp_get_max_threads());
  if (out.thread_keys.size() < static_cast<std::size_t>(n_threads)) out.thread_keys.resize(static_cast<std::size_t>(n_threads));
  std::vector<std::size_t> block(static_cast<std::size_t>(n_threads) + 1);
  for (int t = 0; t <= n_threads; ++t) block[static_cast<std::size_t>(t)] = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(n_threads);
#pragma omp parallel for schedule(static, 1) num_threads(n_threads)
  for (int t = 0; t < n_threads; ++t) {
    std::vector<std::int32_t>& keys = out.thread_keys[static_cast<std::size_t>(t)];
    std::size_t at = 0;
    for (std::size_t p = block[static_cast<std::size_t>(t)]; p < block[static_cast<std::size_t>(t) + 1]; ++p) {
      const std::size_t before = at;
      at = visit(p, keys, at);
      count[p + 1] = static_cast<std::int32_t>(at - before);
    }
    keys.resize(at);
  }
  for (std::size_t p = 0; p < n; ++p) count[p + 1] += count[p];
  out.i.resize(count[n]);
  out.j.resize(count[n]);
  out.image.resize(count[n]);
#pragma omp parallel for schedule(static, 1) num_threads(n_threads)
  for (int t = 0; t < n_threads; ++t) {
    const std::vector<std::int32_t>& keys = out.thread_keys[static_cast<std::size_t>(t)];
    std::copy(keys.begin(), keys.end(), out.j.begin() + count[block[static_cast<std::size_t>(t)]]);
    for (std::size_t p = block[static_cast<std::size_t>(t)]; p < block[static_cast<std::size_t>(t) + 1]; ++p) {
      std::sort(out.j.begin() + count[p], out.j.begin() + count[p + 1]);
      for (std::int32_t e = count[p]; e < count[p + 1]; ++e) {
        out.i[e] = static_cast<std::int32_t>(p);
        out.image[e] = static_cast<std::uint8_t>(out.j[e] & 1);
        out.j[e] >>= 1;
      }
    }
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
