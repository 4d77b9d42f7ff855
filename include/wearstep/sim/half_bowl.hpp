#pragma once
// Turning a full-bowl state into a half-bowl one (bowl.symmetry = half, for `wearstep fork`).
#include <cstddef>

#include "wearstep/state/state.hpp"

namespace wearstep {

struct HalfBowlReport {
  std::size_t kept = 0;          // particles of the half bowl
  std::size_t dropped_other_half = 0;  // particles in y < 0 (their role is taken by the mirrors)
  std::size_t moved_overlap = 0;  // moved from the seam to above the bed: a mirror overlapped them too deeply
  double overlap_limit_m = 0.0;  // the deepest particle overlap of the full state (the limit)
};

// Keeps the particles in y >= 0, renumbered in their order (ids stay equal to indices), with the
// histories of the kept particles' contacts. A kept particle that a mirror image (-x, -y, z)
// overlaps more deeply than any pair of the full state overlaps (the seam must not start with a
// contact the full bowl did not have) moves to a free site above the bed, at rest and without
// history, so the half keeps its share of the particles. Contacts across the seam start
// without history. bowl_radius_m bounds the sites. superquadric: overlaps are the shapes' (else
// the spheres').
HalfBowlReport convert_to_half_bowl(State& s, double bowl_radius_m, bool superquadric);

}  // namespace wearstep
