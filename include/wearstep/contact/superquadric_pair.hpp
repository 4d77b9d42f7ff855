#pragma once
// Contact of two super-quadric particles (the overlap as defined in contact/shape_contact.hpp),
// and the warm starts that carry one step's answer to the next.
//
// Method: bounding spheres (of the boxes), then oriented boxes (15 separating axes),
// reject cheaply; two spheres (m = 2, a = b = c) take the closed form. Then damped Newton on f
// over the sphere of directions (exact gradient pB - pA and Hessian from the closed-form support
// function, kept factored per body; Armijo backtracking), started from the warm start (the last
// normal, carried in the frame of the body whose face it follows), or without one from the best of
// the centre line and the face normals of A and B nearest to it; it stops when the Newton
// decrement (predicted remaining decrease of f) is below tolerance * L, L the smallest
// half-extent of the two shapes. Any f(n) < 0 on the way proves separation and ends the call.
// If Newton does not converge, the fallback is the expanding polytope algorithm (EPA) on the
// Minkowski difference A - B, started from the support points along A's six axis directions and
// expanded towards the origin until it holds it (or a support value below zero proves
// separation), then refined until the support gap of its closest face is below
// fallback_tolerance * L; its normal is then polished by Newton, kept when that converges lower.
// Blocky bodies (m > 2): where a component of the direction vanishes in a body's frame (the
// middle of a face) the support Hessian is infinite, f has a cusp ~|eps|^(m/(m-1)) and the
// quadratic model overshoots it. Three measures: the Hessian is evaluated at |w_i|/h >= 1e-12
// (finite; the decrement test then stays conservative: with the default tolerance the overlap
// error it can hide is below 1e-10 L for 2.5 <= m <= 20); a step that fails and crosses such a
// plane first tries the crossing point; and from a point on a plane, a jump to where the cusp
// term balances the slope across it (closed form from the support function) replaces the slow
// creep off it.
#include "wearstep/contact/shape_contact.hpp"
#include "wearstep/core/contact_counters.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep {

// Super-quadric A (centre xA, orientation qA: body to world) against super-quadric B.
// warm_start: the previous step's ShapeContact::warm_start for this pair, or nullptr.
// counters, if given, records the call when it reaches the narrow phase.
ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA_m, const Quat& qA,
                                       const SuperQuadric& B, const Vec3& xB_m, const Quat& qB,
                                       const ShapeContactOptions& options = {}, const WarmStart* warm_start = nullptr,
                                       ContactCounters* counters = nullptr);
// The same with the orientations as rotation matrices (body to world, orthonormal), for callers
// that keep them per particle.
// With a warm start the oriented-box rejection is skipped. A pair with a warm start was searched
// last step, so it is close, and the boxes almost never separate it (docs/decisions.md). The
// contact found is the same; a separation is then proven by Newton instead of the boxes.
ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA_m, const Eigen::Matrix3d& RA,
                                       const SuperQuadric& B, const Vec3& xB_m, const Eigen::Matrix3d& RB,
                                       const ShapeContactOptions& options = {}, const WarmStart* warm_start = nullptr,
                                       ContactCounters* counters = nullptr);

// Warm starts over two steps. A touching pair's normal turns smoothly from step to step, so the
// last warm start moved on by its last change (linear extrapolation, in the frame of the body it
// is kept in) starts the search within about the square of the change of the minimum, and Newton
// often stops at the start (docs/decisions.md has the iteration counts). The result is the same
// minimum to the tolerance.
// warm_start_step: the change of the warm start's normal from `before` to the next step's
// `after`, in their frame; zero if either is empty or they are kept in different frames.
Vec3 warm_start_step(const WarmStart& before, const WarmStart& after);
// True when two warm starts are both set and kept in the same body's frame.
inline bool same_warm_start_frame(const WarmStart& a, const WarmStart& b) {
  return !a.empty() && !b.empty() && a.frame == b.frame;
}
// The start of the next search: the normal moved on by its last step, in the same frame (the
// search normalises it).
inline WarmStart extrapolated_warm_start(const WarmStart& warm, const Vec3& step) {
  return WarmStart{warm.normal + step, warm.frame};
}

}  // namespace wearstep
