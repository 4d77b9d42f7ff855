#pragma once
// What a contact search of a non-spherical particle returns, the options every such search takes,
// and how a call is counted. Shared by the super-quadric searches against another super-quadric,
// the walls, a triangle and a triangle mesh (contact/superquadric_contact.hpp gathers them).
//
// Overlap definition (pairs, triangles): the penetration depth, i.e. the minimum translation
// distance. With the world support function H_X(u) = max over X of u . p,
//     delta = min over unit n of f(n),   f(n) = H_A(-n) + H_B(n),
// and the minimiser n is the contact normal (unit, from B towards A: moving A by delta n makes
// the two just touch). f(n) is the overlap of the two shapes' extents along n, so min f > 0 means
// touching and -min f is the Euclidean gap otherwise (separating axis theorem). At the minimum the
// deepest points pA (of A, in -n) and pB (of B, in +n) satisfy pB - pA = delta n; the contact point
// is their midpoint. For spheres this is r_A + r_B - |x_A - x_B|, the centre line and the point in
// the middle of the overlap, as in sphere_contact_point.
#include <cstdint>

#include "wearstep/core/contact_counters.hpp"
#include "wearstep/core/types.hpp"

namespace wearstep {

// Which body's frame a pair's warm start is kept in: the frame of the body whose face the
// contact normal follows (contact/superquadric_pair.hpp). Contacts with a wall or a triangle
// keep theirs in the particle's frame (body_a).
enum class WarmStartFrame : std::int32_t { body_a = 0, body_b = 1 };

// Where the next search of a contact starts: the last contact normal, unit, in the body frame
// named by `frame`; a zero normal means no warm start.
struct WarmStart {
  Vec3 normal = Vec3::Zero();
  WarmStartFrame frame = WarmStartFrame::body_a;
  bool empty() const { return !(normal.squaredNorm() > 0.0); }
  bool operator==(const WarmStart&) const = default;
};

struct ShapeContact {
  bool touching = false;
  double overlap_m = 0.0;        // > 0 when touching; otherwise 0 (rejected early) or f at the last direction (<= 0)
  Vec3 normal = Vec3::UnitZ();   // unit, from B (the other body or the wall) towards A
  Vec3 point_m = Vec3::Zero();   // world: midway between the two deepest points
  int iterations = 0;            // Newton iterations of the fast method
  bool used_fallback = false;
  bool failed = false;           // neither method met its tolerance; the best answer found is returned
  double residual = 0.0;         // estimated overlap error / L (Newton decrement, or EPA support gap)
  // Where the next search of this pair starts; pass it back next step (empty: none). Pairs keep
  // it in the frame of the flatter of the two bodies at the contact (the one whose face the
  // normal follows); other contacts in the particle's.
  WarmStart warm_start;
};

struct ShapeContactOptions {
  double tolerance = 1e-12;          // Newton decrement, relative to L
  int max_iterations = 40;
  double fallback_tolerance = 1e-10; // EPA support gap, relative to L
  int max_fallback_iterations = 120;
  double failure_residual = 1e-6;    // a result whose residual is above this is marked failed
  bool polish_fallback = true;       // refine the fallback's normal by Newton (off: the polytope's answer)
};

// Records one narrow-phase call in the counters (core/contact_counters.hpp).
void count_contact(ContactCounters& counters, const ShapeContact& c);

}  // namespace wearstep
