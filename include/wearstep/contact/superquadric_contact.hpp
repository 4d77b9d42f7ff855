#pragma once
// Contact geometry of super-quadric particles: against another super-quadric, a plane, the inner
// wall of a vertical cylinder, a triangle and a triangle mesh. Pure functions: no state, no
// allocation; what the fast method wants to reuse next step comes back in ShapeContact::warm_start
// for the caller to store with the contact history.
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
//
// Method (pairs): bounding spheres (of the boxes), then oriented boxes (15 separating axes),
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
#include <cstdint>
#include <vector>

#include "wearstep/core/contact_counters.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep {

struct ShapeContact {
  bool touching = false;
  double overlap_m = 0.0;        // > 0 when touching; otherwise 0 (rejected early) or f at the last direction (<= 0)
  Vec3 normal = Vec3::UnitZ();   // unit, from B (the other body or the wall) towards A
  Vec3 point_m = Vec3::Zero();   // world: midway between the two deepest points
  int iterations = 0;            // Newton iterations of the fast method
  bool used_fallback = false;
  bool failed = false;           // neither method met its tolerance; the best answer found is returned
  double residual = 0.0;         // estimated overlap error / L (Newton decrement, or EPA support gap)
  // Where the next search of this pair starts; pass it back next step (zero: none). The normal in
  // the frame of the flatter of the two bodies at the contact (the one whose face the normal
  // follows): unit length in A's body frame, length 2 in B's (pairs only; other contacts: A's).
  Vec3 warm_start = Vec3::Zero();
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

// Super-quadric A (centre xA, orientation qA: body to world) against super-quadric B.
// warm_start: the previous step's ShapeContact::warm_start for this pair, or nullptr.
// counters, if given, records the call when it reaches the narrow phase.
ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA_m, const Quat& qA,
                                       const SuperQuadric& B, const Vec3& xB_m, const Quat& qB,
                                       const ShapeContactOptions& options = {}, const Vec3* warm_start = nullptr,
                                       ContactCounters* counters = nullptr);
// The same with the orientations as rotation matrices (body to world, orthonormal), for callers
// that keep them per particle.
// With a warm start the oriented-box rejection is skipped. A pair with a warm start was searched
// last step, so it is close, and the boxes almost never separate it: on case 3 they rejected 44
// of the about 43,000 warm-started pairs per step that had not touched. The contact found is the
// same; a separation is then proven by Newton instead of the boxes.
ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA_m, const Eigen::Matrix3d& RA,
                                       const SuperQuadric& B, const Vec3& xB_m, const Eigen::Matrix3d& RB,
                                       const ShapeContactOptions& options = {}, const Vec3* warm_start = nullptr,
                                       ContactCounters* counters = nullptr);

// Warm starts over two steps. A touching pair's normal turns smoothly from step to step, so the
// last warm start moved on by its last change (linear extrapolation, in the frame of the body it
// is kept in) starts the search within about the square of the change of the minimum, and Newton
// often stops at the start (case 3: the touching searches' iterations fall by a quarter at
// tolerance 1e-12 and by half at 1e-10; docs/performance.md). The result is the same minimum to
// the tolerance.
// warm_start_step: the change from the warm start `before` to the next step's `after`; zero if
// either is zero or they are kept in different frames (the length-2 mark of B's frame).
Vec3 warm_start_step(const Vec3& before, const Vec3& after);
// True when two non-zero warm starts are kept in the same body's frame (both A's or both B's).
inline bool same_warm_start_frame(const Vec3& a, const Vec3& b) {
  return a.squaredNorm() > 0.0 && b.squaredNorm() > 0.0 && (a.squaredNorm() > 2.0) == (b.squaredNorm() > 2.0);
}
// The start of the next search: warm + step (the search normalises it; the frame mark is kept,
// since a step is far shorter than the warm start).
inline Vec3 extrapolated_warm_start(const Vec3& warm, const Vec3& step) { return warm + step; }

// Half-space wall {p : (p - plane_point) . n < 0}, n its outward unit normal (towards the
// particle). Closed form: the deepest point is the support point in -n; overlap is its depth
// below the plane, the normal is n, the point is midway between the deepest point and the plane.
ShapeContact superquadric_plane_contact(const SuperQuadric& A, const Vec3& x_m, const Quat& q,
                                        const Vec3& plane_point_m, const Vec3& plane_normal);

// Inner wall of the cylinder of radius R about the z axis, the particle inside. Exact: the
// overlap is the largest horizontal radius of the particle less R, i.e. max over azimuth phi of
// H_A(u(phi)) - R, u(phi) = (cos phi, sin phi, 0), found by a scan over the particle's angular
// width seen from the axis and Newton from its best point (Brent's method where Newton cannot
// go on: not concave there, e.g. a flat face), to 1e-12 rad in phi, so the overlap is exact to
// rounding for the maximum found. Normal -u(phi*) (radially inwards), point midway between the
// deepest point and the wall along the radius. Where a flat face lies against the wall there are
// two near-equal maxima (the ends of the face, since the wall curves towards them); the larger
// one sampled is reported, so the point may swap ends as the particle turns.
ShapeContact superquadric_cylinder_inner_contact(const SuperQuadric& A, const Vec3& x_m, const Quat& q,
                                                 double bowl_radius_m);

// False when the particle provably stays inside the cylinder of radius R about the z axis (so
// superquadric_cylinder_inner_contact would find no contact), from one support evaluation: with
// rho the centre's distance from the axis, u its radial direction, h_u the particle's support
// along u and r its bounding radius, every point of the particle lies within
// sqrt(rho^2 + 2 rho h_u + r^2) of the axis. R_body: the particle's rotation matrix.
bool superquadric_cylinder_may_touch(const SuperQuadric& A, const Vec3& x_m, const Eigen::Matrix3d& R_body,
                                     double bounding_radius_m, double cylinder_radius_m);

// Super-quadric against triangle (a, b, c), counter-clockwise seen from the front (the face of a
// closed, outward-oriented mesh). Overlap as for pairs with B the triangle, searched feature by
// feature over their normal cones:
//  - front face: normal N, overlap the depth of the particle's deepest point in -N below the
//    plane; taken, without looking further, whenever that point projects inside the triangle
//    (then N is a local minimum of f; for a face of a mesh it is the contact wanted, and for an
//    isolated triangle it is the penetration depth unless the overlap is so large that sliding
//    off over an edge would be shorter);
//  - edges: normals across the edge from N round to -N, a 1-D minimisation of f (a scan, then
//    Newton, or Brent's method where Newton cannot go on; 1e-10 rad), kept if the particle's deepest point projects onto the segment
//    and the minimum is not at N or -N (those belong to the faces);
//  - vertices inside the particle: the vertex's depth (the pair method with B a point), kept if
//    its normal lies in the vertex's normal cone;
// and the least f among the kept ones is returned. An edge minimum with f <= 0 proves separation
// (the edge is the triangle's support along its normals). feature, if given, receives which.
ShapeContact superquadric_triangle_contact(const SuperQuadric& A, const Vec3& x_m, const Quat& q, const Vec3& a_m,
                                           const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& options = {},
                                           TriangleFeature* feature = nullptr);

// Triangles around each vertex of a mesh (CSR), and what of each triangle depends on the mesh
// alone, built once per mesh (rebuild it whenever a vertex moves).
struct MeshAdjacency {
  std::vector<std::int32_t> vert_start;  // #V + 1
  std::vector<std::int32_t> vert_tri;    // triangles around vertex v: vert_tri[vert_start[v] .. vert_start[v+1])
  std::vector<Vec3> normal;              // unit normal of each triangle
  // Per triangle: bit k set if edge k (ab, bc, ca) lies between coplanar triangles, bit 3 + k if
  // vertex k lies inside a flat region (those features are never searched: see below).
  std::vector<std::uint8_t> flat;
};
MeshAdjacency build_mesh_adjacency(const MatrixX3d& V, const MatrixX3i& F);

struct SuperquadricMeshContact {
  std::int32_t triangle = -1;  // owner: lowest triangle index among the merged candidates
  TriangleFeature feature = TriangleFeature::face;
  ShapeContact contact;
};

// Super-quadric against a closed, outward-oriented triangle mesh, in the mesh's frame. The rule
// mirrors SphereMeshContacts: a flat face made of many coplanar triangles gives one contact, a
// genuine (convex) edge or corner one contact.
//  1. Each candidate triangle (the list from a broad phase; nullptr = all triangles) whose box
//     and plane come within the particle's bounding radius gives superquadric_triangle_contact,
//     except that edges between coplanar triangles and vertices inside a flat region are not
//     searched (a contact there is never genuine: it is a neighbour's face contact).
//  2. A touching candidate is genuine only if its feature is also extreme for the mesh around it:
//     no vertex w of a triangle sharing a vertex of the feature lies further along the normal,
//     n . (w - v) <= 1e-7 |w - v|. (A fake edge between coplanar triangles fails this: the
//     neighbour's far vertex lies further along the tilted normal.)
//  3. Genuine candidates whose normals agree within 1e-6 rad and that either lie within 1e-6 of
//     the bounding radius of each other or have features sharing a mesh vertex (a vertex on the
//     edge that carries the contact) are merged. The same mesh feature seen from several
//     triangles is owned by the lowest triangle index, with its values; between different
//     features the deeper one speaks for the contact (within 1e-9 relative: face before edge
//     before vertex, then the lower triangle).
// Candidates are visited in the given order (pass them sorted, as the grid does, for results
// that do not depend on the broad phase). Writes at most max_out contacts sorted by triangle and
// returns their number; throws Error if more would be needed. No allocation.
int superquadric_mesh_contacts(const SuperQuadric& A, const Vec3& x_m, const Quat& q, const MatrixX3d& V,
                               const MatrixX3i& F, const MeshAdjacency& adjacency, const std::int32_t* candidates,
                               int n_candidates, SuperquadricMeshContact* out, int max_out,
                               const ShapeContactOptions& options = {}, ContactCounters* counters = nullptr);

}  // namespace wearstep
