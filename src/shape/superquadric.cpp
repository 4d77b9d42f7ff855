#include "wearstep/shape/superquadric.hpp"

#include <algorithm>
#include <cmath>

namespace wearstep {

namespace {

Vec3 half_extents(const SuperQuadric& s) { return {s.a_m, s.b_m, s.c_m}; }

// The shared part of the support queries. h = ||w||_q is evaluated as wmax ||w/wmax||_q so that
// no power under- or overflows; sigma_i = sgn(w_i) (|w_i|/h)^(q-1) is the gradient of h in w.
struct SupportCore {
  double h = 0.0;
  Vec3 sigma = Vec3::Zero();
  Vec3 omega = Vec3::Zero();  // |w_i| / h
  double q = 2.0;
};

SupportCore support_core(const SuperQuadric& s, const Vec3& d) {
  SupportCore c;
  const Vec3 w = half_extents(s).cwiseProduct(d);
  const Vec3 aw = w.cwiseAbs();
  const double wmax = aw.maxCoeff();
  if (!(wmax > 0.0)) return c;
  if (s.m == 2.0) {
    // Ellipsoid: q = 2, no powers needed.
    c.h = w.norm();
    c.sigma = w / c.h;
    c.omega = aw / c.h;
    return c;
  }
  // With r_i = |w_i| / wmax, e_i = r_i^(q-1) and the sum S = sum r_i^q = sum e_i r_i (>= 1: the
  // largest term is exactly 1): h = wmax S^(1/q), and (|w_i|/h)^(q-1) = e_i S^(-1/m) since
  // (q-1)/q = 1/m. Powers as exp2(x log2 r), within a few ulp of pow at two thirds of its cost;
  // two divisions for the exponents and two for the scales, none per component.
  const double inv_m = 1.0 / s.m, qm1 = 1.0 / (s.m - 1.0), q = 1.0 + qm1;
  c.q = q;
  const double inv_wmax = 1.0 / wmax;
  Vec3 e;
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (aw[i] == wmax) {
      e[i] = 1.0;
      sum += 1.0;
    } else if (aw[i] > 0.0) {
      const double r = aw[i] * inv_wmax;
      e[i] = std::exp2(qm1 * std::log2(r));
      sum += e[i] * r;
    } else {
      e[i] = 0.0;
    }
  }
  const double k = std::exp2(-inv_m * std::log2(sum));  // S^(-1/m)
  c.h = wmax * (k * sum);                                // wmax S^(1/q)
  const double inv_h = 1.0 / c.h;
  for (int i = 0; i < 3; ++i) {
    c.omega[i] = aw[i] * inv_h;
    const double mag = e[i] * k;
    c.sigma[i] = w[i] < 0.0 ? -mag : mag;
  }
  return c;
}

}  // namespace

bool is_valid(const SuperQuadric& s) {
  auto ok = [](double v) { return std::isfinite(v) && v > 0.0; };
  return ok(s.a_m) && ok(s.b_m) && ok(s.c_m) && std::isfinite(s.m) && s.m >= 2.0 && s.m <= 1000.0;
}

double superquadric_volume_m3(const SuperQuadric& s) {
  const double g = std::tgamma(1.0 + 1.0 / s.m);
  return 8.0 * s.a_m * s.b_m * s.c_m * g * g * g / std::tgamma(1.0 + 3.0 / s.m);
}

Vec3 superquadric_second_moments_m5(const SuperQuadric& s) {
  // int x^2 dV = a^3 b c * 8 Gamma(3/m) Gamma(1/m)^2 / (m^3 Gamma(1 + 5/m)); lgamma keeps the
  // large Gamma(1/m) of very blocky shapes from costing precision.
  const double m = s.m;
  const double k = 8.0 / (m * m * m) *
                   std::exp(std::lgamma(3.0 / m) + 2.0 * std::lgamma(1.0 / m) - std::lgamma(1.0 + 5.0 / m));
  const double abc = s.a_m * s.b_m * s.c_m;
  return k * abc * Vec3(s.a_m * s.a_m, s.b_m * s.b_m, s.c_m * s.c_m);
}

Vec3 superquadric_principal_inertia_kg_m2(const SuperQuadric& s, double density_kg_m3) {
  const Vec3 m2 = superquadric_second_moments_m5(s);
  return density_kg_m3 * Vec3(m2.y() + m2.z(), m2.x() + m2.z(), m2.x() + m2.y());
}

double superquadric_bounding_radius_m(const SuperQuadric& s) {
  const Vec3 a = half_extents(s);
  const double amax = a.maxCoeff();
  if (s.m - 2.0 < 1e-12) return amax;
  const double p = 2.0 * s.m / (s.m - 2.0);
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) sum += std::pow(a[i] / amax, p);
  return amax * std::pow(sum, 1.0 / p);
}

double superquadric_equivalent_diameter_m(const SuperQuadric& s) {
  return std::cbrt(6.0 * superquadric_volume_m3(s) / pi);
}

SuperQuadric scaled_to_equivalent_diameter(const SuperQuadric& s, double d_eq_m) {
  const double k = d_eq_m / superquadric_equivalent_diameter_m(s);
  return {k * s.a_m, k * s.b_m, k * s.c_m, s.m};
}

SuperQuadric superquadric_from_equivalent_diameter(double d_eq_m, double b_over_a, double c_over_a, double m) {
  return scaled_to_equivalent_diameter(SuperQuadric{1.0, b_over_a, c_over_a, m}, d_eq_m);
}

double superquadric_inside_outside(const SuperQuadric& s, const Vec3& p) {
  const Vec3 a = half_extents(s);
  double f = 0.0;
  for (int i = 0; i < 3; ++i) f += std::pow(std::abs(p[i] / a[i]), s.m);
  return f;
}

Vec3 superquadric_gradient(const SuperQuadric& s, const Vec3& p) {
  const Vec3 a = half_extents(s);
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    const double u = std::abs(p[i] / a[i]);
    const double mag = s.m / a[i] * std::pow(u, s.m - 1.0);
    g[i] = p[i] < 0.0 ? -mag : mag;
  }
  return g;
}

Vec3 superquadric_normal(const SuperQuadric& s, const Vec3& p) {
  const Vec3 g = superquadric_gradient(s, p);
  const double n = g.norm();
  return n > 0.0 ? Vec3(g / n) : Vec3::Zero();
}

double superquadric_support(const SuperQuadric& s, const Vec3& d) { return support_core(s, d).h; }

double superquadric_support_point(const SuperQuadric& s, const Vec3& d, Vec3& point) {
  const SupportCore c = support_core(s, d);
  point = half_extents(s).cwiseProduct(c.sigma);
  return c.h;
}

double superquadric_support_curvature(const SuperQuadric& s, const Vec3& d, Vec3& point, SupportCurvature& k,
                                      double floor) {
  const SupportCore c = support_core(s, d);
  point = half_extents(s).cwiseProduct(c.sigma);
  if (!(c.h > 0.0)) {
    k = SupportCurvature{};
    return 0.0;
  }
  // Hessian in w: ((q-1)/h) [diag((|w_i|/h)^(q-2)) - sigma sigma^T]; then D_a . D_a for d.
  for (int i = 0; i < 3; ++i) {
    const double om = c.omega[i];
    if (c.q == 2.0)
      k.diag[i] = 1.0;
    else if (om >= floor)
      k.diag[i] = std::abs(c.sigma[i]) / om;
    else
      k.diag[i] = std::pow(floor, c.q - 2.0);
  }
  k.sigma = c.sigma;
  k.coef = (c.q - 1.0) / c.h;
  return c.h;
}

double superquadric_support_hessian(const SuperQuadric& s, const Vec3& d, Vec3& point, Eigen::Matrix3d& H,
                                    double floor) {
  SupportCurvature k;
  const double h = superquadric_support_curvature(s, d, point, k, floor);
  const Vec3 a = half_extents(s);
  Eigen::Matrix3d Hw = k.diag.asDiagonal();
  Hw -= k.sigma * k.sigma.transpose();
  Hw *= k.coef;
  H = a.asDiagonal() * Hw * a.asDiagonal();
  return h;
}

}  // namespace wearstep
