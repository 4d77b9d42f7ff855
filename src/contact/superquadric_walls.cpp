// A super-quadric against the floor (closed form) and the inner wall of the bowl's cylinder
// (a 1-D search over the azimuth).
#include "wearstep/contact/superquadric_walls.hpp"

#include <cmath>

#include "superquadric_line_search.hpp"
#include "superquadric_search.hpp"

namespace wearstep {

using namespace sq_detail;

ShapeContact superquadric_plane_contact(const SuperQuadric& A, const Vec3& x, const Quat& q, const Vec3& plane_point,
                                        const Vec3& plane_normal) {
  ShapeContact c;
  const Mat3 R = q.normalized().toRotationMatrix();
  const Vec3 n = plane_normal.normalized();
  Vec3 pl;
  superquadric_support_point(A, R.transpose() * (-n), pl);
  const Vec3 p = R * pl;  // deepest point relative to the centre
  const double depth = n.dot(plane_point - x) - n.dot(p);
  c.overlap_m = depth;
  c.touching = depth > 0.0;
  c.normal = n;
  c.point_m = x + p + 0.5 * depth * n;
  c.warm_start = WarmStart{R.transpose() * n, WarmStartFrame::body_a};
  return c;
}

bool superquadric_cylinder_may_touch(const SuperQuadric& A, const Vec3& x, const Mat3& R, double r_bound,
                                     double cylinder_radius_m, const SupportBound* bound) {
  const double rho2 = x.x() * x.x() + x.y() * x.y();
  if (!(rho2 > 0.0)) return true;
  const double rho = std::sqrt(rho2);
  const Vec3 u(x.x() / rho, x.y() / rho, 0.0);
  // |p_xy|^2 = rho^2 + 2 rho (u . s) + |s_xy|^2 for the point p = x + s; u . s <= h_u, |s| <= r.
  // (The reach grows with h_u, so a bound that rules the wall out rules it out for h_u too.)
  const Vec3 d = R.transpose() * u;
  auto reaches = [&](double h_u) {
    const double reach2 = rho2 + 2.0 * rho * h_u + r_bound * r_bound;
    return !(reach2 * (1.0 + 1e-12) < cylinder_radius_m * cylinder_radius_m);  // (a margin for rounding)
  };
  if (bound && !reaches(superquadric_support_upper_bound(A, *bound, d))) return false;
  return reaches(superquadric_support(A, d));
}

ShapeContact superquadric_cylinder_inner_contact(const SuperQuadric& A, const Vec3& x, const Quat& q,
                                                 double bowl_radius_m, const ShapeFactors* factors) {
  ShapeContact c;
  const double r_bound = factors ? factors->bounding_radius_m : superquadric_bounding_radius_m(A);
  const double rho = std::hypot(x.x(), x.y());
  if (rho + r_bound <= bowl_radius_m) return c;
  const Mat3 R = q.normalized().toRotationMatrix();
  const Mat3 Rt = R.transpose();
  // H(phi) = u . x + h(R^T u): the particle's extent along the horizontal direction u(phi).
  auto neg_extent = [&](double phi) {
    const Vec3 u(std::cos(phi), std::sin(phi), 0.0);
    return -(u.dot(x) + superquadric_support(A, Rt * u));
  };
  // With p the world support point along u and u' = du/dphi: H' = u' . p and
  // H'' = u'^T R H R^T u' - H (u'' = -u; H the support Hessian), for Newton on -H.
  Vec3 p_last;  // the world support point of neg_extent3's last evaluation
  auto neg_extent3 = [&](double phi, double& g, double& g1, double& g2) {
    const double c = std::cos(phi), sn = std::sin(phi);
    const Vec3 u(c, sn, 0.0), du(-sn, c, 0.0);
    Vec3 sl;
    SupportCurvature k;
    const double h = superquadric_support_curvature(A, Rt * u, sl, k);
    const Vec3& p = p_last = x + R * sl;
    const double extent = u.dot(x) + h;
    g = -extent;
    g1 = -du.dot(p);
    g2 = extent - support_quadratic_form(A, k, Rt * du);
  };
  const double phi_x = std::atan2(x.y(), x.x());
  const double half = rho > r_bound ? std::asin(r_bound / rho) : pi;
  double g;
  bool refined = false;
  double phi = scan_newton_minimise(neg_extent, neg_extent3, phi_x - half, phi_x + half, 8, 1e-12,
                                    1e-15 * (rho + r_bound), g, &refined);
  Vec3 pl;
  Vec3 p = p_last;  // deepest point, world (where Newton converged, its last evaluation was at phi)
  if (!refined) {
    superquadric_support_point(A, Rt * Vec3(std::cos(phi), std::sin(phi), 0.0), pl);
    p = x + R * pl;
  }
  // Where Brent ran instead of Newton it leaves phi good to ~1e-8 (the maximum is flat); at the
  // maximum the support point lies at azimuth phi, so step phi to the azimuth of p while that
  // does not lower the extent (it contracts by about the particle's curvature radius over R; on a
  // flat face it would not).
  for (int it = 0; it < 3 && !refined; ++it) {
    const double phi_new = std::atan2(p.y(), p.x());
    const double g_new = neg_extent(phi_new);
    if (!(g_new <= g + 1e-15 * std::abs(g))) break;
    phi = phi_new;
    g = g_new;
    superquadric_support_point(A, Rt * Vec3(std::cos(phi), std::sin(phi), 0.0), pl);
    p = x + R * pl;
  }
  const double rho_p = std::hypot(p.x(), p.y());
  const double depth = rho_p - bowl_radius_m;
  const Vec3 u(p.x() / rho_p, p.y() / rho_p, 0.0);  // radial direction of the deepest point
  c.overlap_m = depth;
  c.touching = depth > 0.0;
  c.normal = -u;
  c.point_m = p - 0.5 * depth * u;
  c.warm_start = WarmStart{Rt * c.normal, WarmStartFrame::body_a};
  return c;
}

}  // namespace wearstep
