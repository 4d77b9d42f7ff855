#pragma once
// What the super-quadric contact searches share (private to src/contact/): a convex body for the
// support-function methods, the evaluation of f(n) = H_A(-n) + H_B(n) with what its Hessian is
// made of, and the solvers each search file provides to the others (Newton over the sphere of
// directions, the polytope fallback, the two together, and the triangle search the mesh search
// runs on each candidate). The evaluations are inline: they are the inner loop of every search,
// and the callers in other files must still inline them.
#include <algorithm>
#include <cmath>
#include <limits>

#include "wearstep/contact/shape_contact.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep::sq_detail {

using Mat3 = Eigen::Matrix3d;
// A convex body for the support-function methods: a super-quadric, or a point (shape == nullptr).
struct Body {
  const SuperQuadric* shape = nullptr;
  Vec3 x = Vec3::Zero();  // centre, in the frame of the call (shifted for precision)
  Mat3 R = Mat3::Identity();
};

// World support of a body in direction u: returns H(u) and writes the support point.
inline double body_support(const Body& b, const Vec3& u, Vec3& p) {
  if (!b.shape) {
    p = b.x;
    return u.dot(b.x);
  }
  Vec3 pl;
  const double h = superquadric_support_point(*b.shape, b.R.transpose() * u, pl);
  p = b.x + b.R * pl;
  return h + u.dot(b.x);
}

// One body's part of f at a direction: the direction queried in the body's frame (R^T (-n) for
// A, R^T n for B) and the support function's curvature there (factored; coef = 0 for a point).
struct Side {
  Vec3 d = Vec3::Zero();
  SupportCurvature k;
};

// f(n) = H_A(-n) + H_B(n) with the deepest points and what the Hessian of f is made of.
struct Eval {
  Vec3 n = Vec3::UnitZ();
  double f = 0.0;
  Vec3 pA = Vec3::Zero(), pB = Vec3::Zero();
  Side sA, sB;
};

inline double side_support(const Body& b, const Vec3& u, Vec3& p, Side& side) {
  if (!b.shape) {
    p = b.x;
    side = Side{};
    return u.dot(b.x);
  }
  side.d = b.R.transpose() * u;
  Vec3 pl;
  const double h = superquadric_support_curvature(*b.shape, side.d, pl, side.k);
  p = b.x + b.R * pl;
  return h + u.dot(b.x);
}

inline void evaluate(const Body& A, const Body& B, const Vec3& n, Eval& e) {
  e.n = n;
  if (!A.shape || !B.shape) {
    e.f = side_support(A, -n, e.pA, e.sA) + side_support(B, n, e.pB, e.sB);
    return;
  }
  // Both bodies' queries at once (the same arithmetic as side_support on each, overlapped).
  const Vec3 uA = -n;
  e.sA.d = A.R.transpose() * uA;
  e.sB.d = B.R.transpose() * n;
  SupportQuery qA, qB;
  superquadric_support_curvature_pair(*A.shape, e.sA.d, *B.shape, e.sB.d, qA, qB);
  e.sA.k = qA.curvature;
  e.sB.k = qB.curvature;
  e.pA = A.x + A.R * qA.point_m;
  e.pB = B.x + B.R * qB.point_m;
  e.f = (qA.h_m + uA.dot(A.x)) + (qB.h_m + n.dot(B.x));
}

// A body's tangent vectors t1, t2 in its frame, and its part of the Hessian of f on them:
// adds t_j^T H t_k to h00, h01, h11.
struct SideTangents {
  Vec3 r1 = Vec3::Zero(), r2 = Vec3::Zero();  // R^T t1, R^T t2
};
inline void add_side_hessian(const Body& b, const Side& side, const Vec3& t1, const Vec3& t2, SideTangents& st,
                             double& h00, double& h01, double& h11) {
  if (!b.shape) return;
  st.r1 = b.R.transpose() * t1;
  st.r2 = b.R.transpose() * t2;
  const Vec3 a(b.shape->a_m, b.shape->b_m, b.shape->c_m);
  const Vec3 u1 = a.cwiseProduct(st.r1), u2 = a.cwiseProduct(st.r2);
  const Vec3& dg = side.k.diag;
  const double s1 = side.k.sigma.dot(u1), s2 = side.k.sigma.dot(u2);
  h00 += side.k.coef * (dg.dot(u1.cwiseProduct(u1)) - s1 * s1);
  h11 += side.k.coef * (dg.dot(u2.cwiseProduct(u2)) - s2 * s2);
  h01 += side.k.coef * (dg.dot(u1.cwiseProduct(u2)) - s1 * s2);
}

inline double min_half_extent(const SuperQuadric& s) { return std::min({s.a_m, s.b_m, s.c_m}); }

// r^T H r for a support query's factored Hessian H (SupportCurvature), r in the body frame:
// coef (sum diag_i w_i^2 - (sigma . w)^2) with w = (a, b, c) * r.
inline double support_quadratic_form(const SuperQuadric& A, const SupportCurvature& k, const Vec3& r) {
  const Vec3 w = Vec3(A.a_m, A.b_m, A.c_m).cwiseProduct(r);
  const double sw = k.sigma.dot(w);
  return k.coef * (k.diag.dot(w.cwiseProduct(w)) - sw * sw);
}

// ---- Newton over the sphere of directions (superquadric_direction_search.cpp).

struct NewtonResult {
  Eval e;
  int iterations = 0;
  bool converged = false;
  bool separated = false;
  double decrement = std::numeric_limits<double>::infinity();
};

// Damped Newton for min f over unit n: Riemannian Hessian P M P - f P on the tangent plane
// (exponential-map steps), its eigenvalues taken in magnitude and floored, at most 0.5 rad per step,
// Armijo backtracking. Stops on a small Newton decrement g^T H^-1 g / 2 (the predicted remaining
// decrease of f), or at once on f < 0 (separation proven).
NewtonResult newton(const Body& A, const Body& B, const Vec3& n0, double L, const ShapeContactOptions& o);

// ---- Expanding polytope on the Minkowski difference A - B (superquadric_epa.cpp): the fallback
// where Newton does not converge; its normal n and the support gap that bounds its error.

struct EpaResult {
  bool separated = false;
  bool converged = false;
  Vec3 n = Vec3::UnitZ();  // contact normal (from B towards A)
  double gap = std::numeric_limits<double>::infinity();  // upper - lower bound of the overlap
};

EpaResult epa(const Body& A, const Body& B, double L, const ShapeContactOptions& o);

// ---- Both (superquadric_pair.cpp).

// Fast method, then the fallback; the shared core of pairs and point-in-particle depths.
// B's frame is the call's origin; `origin` is added back to the reported point.
ShapeContact solve(const Body& A, const Body& B, const Vec3& n0, double L, const ShapeContactOptions& o,
                   const Vec3& origin);

// ---- One triangle, feature by feature (superquadric_triangle.cpp).

// What the mesh knows of a triangle's features: which the search may skip (flat ones are never
// genuine), each edge's normal cone, and whether a feature is genuine at a normal. A triangle of
// a mesh has no business reporting a normal that is not its feature's for the mesh: deep in a
// particle that is bigger than the triangles, the lone triangle's least overlap is often at such
// a normal (across an edge towards the back of the mesh, a vertex's nearest way out sideways),
// and a triangle that kept it would hide its genuine features.
struct FeatureMask {
  bool edge[3] = {true, true, true};    // ab, bc, ca
  bool vertex[3] = {true, true, true};  // a, b, c
  // Edge k's normals n(theta) = cos theta N + sin theta u (u in the plane, across the edge, away
  // from the triangle) for theta in [0, edge_cone_rad[k]]: the angle to the other triangle's
  // normal on the edge, <= 0 for a concave or flat edge; pi for a lone triangle (every normal).
  double edge_cone_rad[3] = {pi, pi, pi};
  // Whether an edge or vertex feature of the triangle is genuine at normal n (nullptr: always).
  bool (*genuine)(const void* context, TriangleFeature feature, const Vec3& n) = nullptr;
  const void* context = nullptr;
};

// Cheap certified rejections for the triangles of one particle (the mesh search passes them;
// a single triangle's search runs without). Each rejects only where the full search reports the
// triangle apart too, so a mesh search with them finds the same contacts and counts the same
// searches; only the values of an apart answer (overlap, normal) differ: the answer is then the
// default ShapeContact.
//  - the face: the particle in front of the plane by the support's upper bound
//    (shape/superquadric.hpp), or by the last exact support query in a nearby direction u
//    (|h(u') - h(u)| <= r |u' - u|, r the bounding radius: the triangles around a particle
//    mostly share their normal);
//  - an edge the search visits: f < 0, by the bound or by one exact query at the scan point the
//    bound ranks first, at one of the directions its scan tries (its search then finds f <= 0
//    there and returns apart; the margin, far above rounding, covers Newton's acceptance of
//    steps that rise by rounding);
//  - a vertex: outside the particle's box or its bounding ellipsoid (its depth is then not
//    searched, as for any vertex outside).
struct TriangleShortcuts {
  SupportBound bound;
  bool face_cached = false;  // the last face query: direction (particle frame of the call) and value
  Vec3 face_u = Vec3::Zero();
  double face_h = 0.0;
  // Directions n that separated the particle from an earlier triangle of the call, with h, the
  // particle's support along -n (or a bound above it): a triangle with h + max_k n . v_k < 0 is
  // apart too, at three dot products (neighbouring triangles mostly share their separating
  // directions). The newest replaces the oldest.
  static constexpr int max_separating = 4;
  int n_separating = 0, next_separating = 0;
  Vec3 separating_n[max_separating];
  double separating_h[max_separating];
  void add_separating(const Vec3& n, double h) {
    separating_n[next_separating] = n;
    separating_h[next_separating] = h;
    next_separating = (next_separating + 1) % max_separating;
    n_separating = std::min(n_separating + 1, max_separating);
  }
};

// The unit direction in a triangle's plane (normal N) across its edge p0 p1, away from the
// opposite vertex opp: the edge's normals are cos theta N + sin theta u.
Vec3 edge_outward(const Vec3& p0, const Vec3& p1, const Vec3& opp, const Vec3& N);

// R: the particle's rotation matrix (of q normalised); r_bound: its bounding radius.
ShapeContact triangle_contact(const SuperQuadric& A, const Vec3& x, const Mat3& R, double r_bound, const Vec3& a_m,
                              const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& o, const FeatureMask& mask,
                              TriangleFeature& feature, TriangleShortcuts* shortcuts = nullptr);

}  // namespace wearstep::sq_detail
