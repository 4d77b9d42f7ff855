#pragma once
// Broad phase for particle pairs: a cell grid builds a Verlet list of every pair closer than
// r_i + r_j + margin, in O(N). The list is sorted by (i, j, image), i < j, so anything computed
// per pair and reduced in list order is independent of the thread count.
//
// Half bowl (a periodic seam along the plane y = 0, for a scene with two-fold symmetry about
// the z axis): the particles live in y >= 0 and stand for themselves and for their images
// R x = (-x, -y, z) in the other half. A pair with image = 1 is particle i with the image of
// particle j (i <= j: a particle near the axis can touch its own image).
#include <cstdint>
#include <vector>

#include "wearstep/core/types.hpp"

namespace wearstep {

// One entry of the cell grid, in cell order: position (a ghost's is its image's), radius and
// the key 2 q + image that a pair with it would carry.
struct CellEntry {
  Vec3 x_m;
  double radius_m;
  std::int32_t key;
};

struct PairList {
  std::vector<std::int32_t> i, j;
  std::vector<std::uint8_t> image;  // 1: the pair is i with the image R x_j of j (half bowl)
  std::size_t size() const { return i.size(); }
  // first[p]: index of particle p's first pair as i (its pairs are first[p] .. first[p + 1] - 1).
  std::vector<std::int32_t> first;
  // The cell grid of the last build, kept so that rebuilds reuse the storage.
  std::vector<std::int32_t> cell_of, cell_start, count;
  std::vector<CellEntry> packed;  // the grid's entries, cell by cell
  std::vector<std::vector<std::int32_t>> thread_keys;  // each thread's keys during a build
};

// Rebuilds `out` (reusing its storage). `margin_m` >= 0 is the Verlet skin. `half_bowl`: also
// list the pairs of particles with images across the seam.
void build_pair_list(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double margin_m,
                     PairList& out, bool half_bowl = false);

// The half-turn about the z axis that maps a half bowl onto the other: (x, y, z) -> (-x, -y, z).
// It maps positions, velocities, angular velocities, forces and torques alike (a rotation).
inline Vec3 half_turn(const Vec3& v) { return Vec3(-v.x(), -v.y(), v.z()); }
// The half turn applied to a body's orientation (body to world): R -> diag(-1, -1, 1) R, exact.
inline Eigen::Matrix3d half_turn_rotation(const Eigen::Matrix3d& R) {
  Eigen::Matrix3d turned = R;
  turned.row(0) = -R.row(0);
  turned.row(1) = -R.row(1);
  return turned;
}

// Per-particle view of a pair list: particle p owns entries [start[p], start[p+1]), one per
// pair it belongs to (two for a particle and its own image), in increasing (partner, image); pair k is entry slot_i[k] of its particle i
// and entry slot_j[k] of its particle j.
struct PairIncidence {
  std::vector<std::int32_t> start, slot_i, slot_j;
};
void build_pair_incidence(const PairList& pairs, std::size_t n_particles, PairIncidence& out);

}  // namespace wearstep
