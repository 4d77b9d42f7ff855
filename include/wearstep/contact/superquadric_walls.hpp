#pragma once
// A super-quadric particle against the walls: a half-space (the floor) and the inner wall of a
// vertical cylinder (the bowl). Closed form or 1-D searches; the result as in
// contact/shape_contact.hpp, with the warm start in the particle's frame.
#include "wearstep/contact/shape_contact.hpp"
#include "wearstep/core/types.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep {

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
// factors: A's (superquadric_factors), or nullptr to compute them here.
ShapeContact superquadric_cylinder_inner_contact(const SuperQuadric& A, const Vec3& x_m, const Quat& q,
                                                 double bowl_radius_m, const ShapeFactors* factors = nullptr);

// False when the particle provably stays inside the cylinder of radius R about the z axis (so
// superquadric_cylinder_inner_contact would find no contact), from one support evaluation: with
// rho the centre's distance from the axis, u its radial direction, h_u the particle's support
// along u and r its bounding radius, every point of the particle lies within
// sqrt(rho^2 + 2 rho h_u + r^2) of the axis. R_body: the particle's rotation matrix. With the
// shape's support bound factors (bound, may be nullptr) the test is first made with the upper
// bound of h_u (shape/superquadric.hpp), which decides most particles without a support
// evaluation; the answer is the same.
bool superquadric_cylinder_may_touch(const SuperQuadric& A, const Vec3& x_m, const Eigen::Matrix3d& R_body,
                                     double bounding_radius_m, double cylinder_radius_m,
                                     const SupportBound* bound = nullptr);

}  // namespace wearstep
