#pragma once
// Super-quadric particle shapes |x/a|^m + |y/b|^m + |z/c|^m = 1 in the body frame (docs/physics.md
// section 5). Only convex shapes are allowed (m >= 2); m = 2 is an ellipsoid, large m a rounded box.
//
// Everything here is a pure function of the shape, in the body frame, with no allocation, so the
// contact code can call it per contact. World-frame use: d_local = R^T d_world, point_world =
// x + R point_local.
//
// Size measure for the particle size distribution: the equivalent-volume diameter
// d_eq = (6 V / pi)^(1/3), the diameter of the sphere with the same volume. It is 2a for a sphere
// and does not depend on how blocky the particle is, so mass scales as d_eq^3 for every shape.
#include <algorithm>
#include <cmath>

#include "wearstep/core/types.hpp"

namespace wearstep {

struct SuperQuadric {
  double a_m = 0.0;  // half-extent along body x
  double b_m = 0.0;  // half-extent along body y
  double c_m = 0.0;  // half-extent along body z
  double m = 2.0;    // blockiness, >= 2
};

// True for a sphere: m = 2 and a = b = c (the closed forms of the contact code apply).
inline bool is_sphere(const SuperQuadric& s) { return s.m == 2.0 && s.a_m == s.b_m && s.b_m == s.c_m; }

// True when the half-extents are positive and finite and 2 <= m <= 1000.
bool is_valid(const SuperQuadric& s);

// V = 8abc Gamma(1+1/m)^3 / Gamma(1+3/m).
double superquadric_volume_m3(const SuperQuadric& s);

// Second moments of volume (int x^2 dV, int y^2 dV, int z^2 dV), body frame.
Vec3 superquadric_second_moments_m5(const SuperQuadric& s);

// Principal moments of inertia about the centre, body axes: I_xx = rho (int y^2 + int z^2), ...
Vec3 superquadric_principal_inertia_kg_m2(const SuperQuadric& s, double density_kg_m3);

// Radius of the smallest centred sphere holding the shape: the largest |x| over the surface.
// Exact: R = ||(a, b, c)||_p with p = 2m/(m-2) (the Lagrange condition on |x|^2 restricted to the
// surface; the stationary point with every coordinate non-zero is the maximum), max(a, b, c) at m = 2.
double superquadric_bounding_radius_m(const SuperQuadric& s);

// Equivalent-volume diameter (6V/pi)^(1/3): the size measure of the PSD.
double superquadric_equivalent_diameter_m(const SuperQuadric& s);

// The same shape scaled uniformly so that its equivalent-volume diameter is d_eq_m.
SuperQuadric scaled_to_equivalent_diameter(const SuperQuadric& s, double d_eq_m);

// Shape with the given equivalent-volume diameter, aspect ratios b/a and c/a, and blockiness.
SuperQuadric superquadric_from_equivalent_diameter(double d_eq_m, double b_over_a, double c_over_a, double m);

// Inside-outside function F = |x/a|^m + |y/b|^m + |z/c|^m: < 1 inside, 1 on the surface.
double superquadric_inside_outside(const SuperQuadric& s, const Vec3& p_local_m);

// Gradient of F at p (body frame); finite everywhere for m >= 2.
Vec3 superquadric_gradient(const SuperQuadric& s, const Vec3& p_local_m);

// Outward unit normal at a surface point (the normalised gradient).
Vec3 superquadric_normal(const SuperQuadric& s, const Vec3& p_local_m);

// Support function h(d) = max over the shape of d . x, body frame, d need not be unit.
// Closed form h(d) = ||w||_q with w = (a d_x, b d_y, c d_z) and q = m/(m-1).
double superquadric_support(const SuperQuadric& s, const Vec3& d_local);

// An upper bound of the support function for cheap certified rejections: h(d) <= U(d) =
// min(||w||_1, k_e ||w||_2, k_o ||w||_inf) with w = (a d_x, b d_y, c d_z). With t_i = |x_i| / a_i on
// the surface (sum t_i^m = 1), the power means give sum t_i <= 3^(1 - 1/m) and
// sum t_i^2 <= 3^(1 - 2/m), so the shape lies inside its box, inside the ellipsoid with
// half-extents 3^(1/2 - 1/m) (a, b, c) and inside the octahedron sum |x_i| / a_i <= 3^(1 - 1/m);
// U is the least of their support functions. Exact along the body axes (box) and the diagonals
// (ellipsoid and octahedron); no powers, so it costs a few products against the support's six
// libm calls. The factors depend on m alone: compute them once per shape.
struct SupportBound {
  double ellipsoid = 1.0;   // k_e = 3^(1/2 - 1/m)
  double octahedron = 1.0;  // k_o = 3^(1 - 1/m)
};
SupportBound superquadric_support_bound(const SuperQuadric& s);

// What the wall and blade searches need of a shape besides its half-extents (powers of m),
// computed once per particle rather than per query: the same values either way.
struct ShapeFactors {
  double bounding_radius_m = 0.0;  // superquadric_bounding_radius_m
  SupportBound bound;              // superquadric_support_bound
};
ShapeFactors superquadric_factors(const SuperQuadric& s);
inline double superquadric_support_upper_bound(const SuperQuadric& s, const SupportBound& k, const Vec3& d_local) {
  const Vec3 w = Vec3(s.a_m * d_local.x(), s.b_m * d_local.y(), s.c_m * d_local.z()).cwiseAbs();
  const double l1 = w.x() + w.y() + w.z();
  const double l2 = k.ellipsoid * std::sqrt(w.squaredNorm());
  const double linf = k.octahedron * std::max(w.x(), std::max(w.y(), w.z()));
  // (The factor covers the rounding of U and of the support function itself.)
  return std::min(l1, std::min(l2, linf)) * (1.0 + 1e-12);
}

// A lower bound of the support function, from the same w: with q = m / (m - 1) <= 2 (m >= 2),
// ||w||_q >= ||w||_2, and by Hoelder's inequality ||w||_1 <= 3^(1 - 1/q) ||w||_q = 3^(1/m) ||w||_q,
// so h(d) >= L(d) = max(||w||_2, 3^(-1/m) ||w||_1): the shape holds its ellipsoid with
// half-extents (a, b, c) and the box with half-extents 3^(-1/m) (a, b, c), whose corners lie on
// its surface. Exact along the body axes (the ellipsoid) and the diagonals (the box's corners).
// 3^(-1/m) is k_o / 3.
inline double superquadric_support_lower_bound(const SuperQuadric& s, const SupportBound& k, const Vec3& d_local) {
  const Vec3 w = Vec3(s.a_m * d_local.x(), s.b_m * d_local.y(), s.c_m * d_local.z()).cwiseAbs();
  const double l1 = (k.octahedron / 3.0) * (w.x() + w.y() + w.z());
  const double l2 = std::sqrt(w.squaredNorm());
  // (The factor covers the rounding of L, of k_o's own upward factor and of the support function.)
  return std::max(l1, l2) * (1.0 - 1e-12);
}

// Support point: the surface point where d . x is largest (x_i = a_i sgn(w_i) (|w_i| / h)^(q-1)).
// Returns h(d); writes the point. d = 0 gives h = 0 and the centre.
double superquadric_support_point(const SuperQuadric& s, const Vec3& d_local, Vec3& point_local_m);

// Support value, point and Hessian of h with respect to d (body frame, symmetric, H d = 0 by
// homogeneity). The Hessian is the radius-of-curvature tensor at the support point; it is
// infinite where a component of w vanishes and m > 2 (the middle of a flat-ish face): components
// |w_i| / h below `floor` are evaluated at `floor` so that it stays finite.
double superquadric_support_hessian(const SuperQuadric& s, const Vec3& d_local, Vec3& point_local_m,
                                    Eigen::Matrix3d& hessian_m, double floor = 1e-12);

// The same Hessian in factored form, H = coef D_a (diag(diag) - sigma sigma^T) D_a with D_a =
// diag(a, b, c): a quadratic form u^T H v then costs a few products instead of the matrix.
// Zero coef (and H = 0) where d = 0.
struct SupportCurvature {
  double coef = 0.0;          // (q - 1) / h, q = m / (m - 1)
  Vec3 diag = Vec3::Zero();   // (|w_i| / h)^(q - 2), floored as above
  Vec3 sigma = Vec3::Zero();  // gradient of h in w = D_a d
};
double superquadric_support_curvature(const SuperQuadric& s, const Vec3& d_local, Vec3& point_local_m,
                                      SupportCurvature& curvature, double floor = 1e-12);

// The same query for two bodies at once (e.g. both sides of a pair's f = h_A + h_B): each
// result is bit for bit what superquadric_support_curvature gives on its own, but the two chains
// of dependent libm calls overlap, which is faster than two calls one after the other.
struct SupportQuery {
  double h_m = 0.0;
  Vec3 point_m = Vec3::Zero();
  SupportCurvature curvature;
};
void superquadric_support_curvature_pair(const SuperQuadric& sA, const Vec3& dA_local, const SuperQuadric& sB,
                                      const Vec3& dB_local, SupportQuery& qA, SupportQuery& qB,
                                      double floor = 1e-12);

}  // namespace wearstep
