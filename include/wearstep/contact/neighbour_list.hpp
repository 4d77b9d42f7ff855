#pragma once
// Broad phase for particle pairs: a cell grid builds a Verlet list of every pair closer than
// r_i + r_j + margin, in O(N). The list is sorted by (i, j), i < j, so anything computed per pair
// and reduced in list order is independent of the thread count.
#include <cstdint>
#include <vector>

#include "wearstep/core/types.hpp"

namespace wearstep {

struct PairList {
  std::vector<std::int32_t> i, j;
  std::size_t size() const { return i.size(); }
  // The cell grid of the last build, kept so that rebuilds reuse the storage.
  std::vector<std::int32_t> cell_of, cell_start, cell_particles, count;
};

// Rebuilds `out` (reusing its storage). `margin_m` >= 0 is the Verlet skin.
void build_pair_list(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double margin_m,
                     PairList& out);

// Per-particle view of a pair list: particle p owns entries [start[p], start[p+1]), one per
// pair it belongs to, in increasing partner index; pair k is entry slot_i[k] of its particle i
// and entry slot_j[k] of its particle j.
struct PairIncidence {
  std::vector<std::int32_t> start, slot_i, slot_j;
};
void build_pair_incidence(const PairList& pairs, std::size_t n_particles, PairIncidence& out);

}  // namespace wearstep
