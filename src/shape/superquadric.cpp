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

// The support queries of N bodies at once, stage by stage: each stage's libm calls are
// independent across the bodies, so the processor overlaps the N chains of dependent calls
// (log2, exp2, then log2 and exp2 of the sum) instead of running them one after the other.
// Every body gets exactly the arithmetic of a query on its own (N = 1).
template <int N>
void support_cores(const SuperQuadric* const s[N], const Vec3* const d[N], SupportCore c[N]) {
  Vec3 w[N], aw[N], r[N], e[N];
  double wmax[N], inv_m[N], qm1[N], sum[N], lsum[N];
  bool general[N];  // m > 2 and d != 0: the powers below
  for (int b = 0; b < N; ++b) {
    c[b] = SupportCore{};
    w[b] = half_extents(*s[b]).cwiseProduct(*d[b]);
    aw[b] = w[b].cwiseAbs();
    wmax[b] = aw[b].maxCoeff();
    general[b] = false;
    if (!(wmax[b] > 0.0)) continue;
    if (s[b]->m == 2.0) {
      // Ellipsoid: q = 2, no powers needed.
      c[b].h = w[b].norm();
      c[b].sigma = w[b] / c[b].h;
      c[b].omega = aw[b] / c[b].h;
      continue;
    }
    // With r_i = |w_i| / wmax, e_i = r_i^(q-1) and the sum S = sum r_i^q = sum e_i r_i (>= 1:
    // the largest term is exactly 1): h = wmax S^(1/q), and (|w_i|/h)^(q-1) = e_i S^(-1/m) since
    // (q-1)/q = 1/m. Powers as exp2(x log2 r), within a few ulp of pow at two thirds of its
    // cost; two divisions for the exponents and two for the scales, none per component.
    general[b] = true;
    inv_m[b] = 1.0 / s[b]->m;
    qm1[b] = 1.0 / (s[b]->m - 1.0);
    c[b].q = 1.0 + qm1[b];
    const double inv_wmax = 1.0 / wmax[b];
    for (int i = 0; i < 3; ++i) {
      r[b][i] = aw[b][i] * inv_wmax;
      // (e holds log2 r until the next stage)
      e[b][i] = (aw[b][i] != wmax[b] && aw[b][i] > 0.0) ? std::log2(r[b][i]) : 0.0;
    }
  }
  for (int b = 0; b < N; ++b) {
    if (!general[b]) continue;
    sum[b] = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (aw[b][i] == wmax[b]) {
        e[b][i] = 1.0;
        sum[b] += 1.0;
      } else if (aw[b][i] > 0.0) {
        e[b][i] = std::exp2(qm1[b] * e[b][i]);
        sum[b] += e[b][i] * r[b][i];
      } else {
        e[b][i] = 0.0;
      }
    }
  }
  for (int b = 0; b < N; ++b)
    if (general[b]) lsum[b] = std::log2(sum[b]);
  for (int b = 0; b < N; ++b) {
    if (!general[b]) continue;
    const double k = std::exp2(-inv_m[b] * lsum[b]);  // S^(-1/m)
    c[b].h = wmax[b] * (k * sum[b]);                  // wmax S^(1/q)
    const double inv_h = 1.0 / c[b].h;
    for (int i = 0; i < 3; ++i) {
      c[b].omega[i] = aw[b][i] * inv_h;
      const double mag = e[b][i] * k;
      c[b].sigma[i] = w[b][i] < 0.0 ? -mag : mag;
    }
  }
}

SupportCore support_core(const SuperQuadric& s, const Vec3& d) {
  const SuperQuadric* sp[1] = {&s};
  const Vec3* dp[1] = {&d};
  SupportCore c[1];
  support_cores<1>(sp, dp, c);
  return c[0];
}

// The curvature factors of a support query (superquadric_support_curvature).
void curvature_of(const SupportCore& c, SupportCurvature& k, double floor) {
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

SupportBound superquadric_support_bound(const SuperQuadric& s) {
  const double k = std::pow(3.0, -1.0 / s.m);  // 3^(-1/m)
  return SupportBound{std::sqrt(3.0) * k * (1.0 + 1e-15), 3.0 * k * (1.0 + 1e-15)};
}

ShapeFactors superquadric_factors(const SuperQuadric& s) {
  return ShapeFactors{superquadric_bounding_radius_m(s), superquadric_support_bound(s)};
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
  curvature_of(c, k, floor);
  return c.h;
}

void superquadric_support_curvature_pair(const SuperQuadric& sA, const Vec3& dA, const SuperQuadric& sB,
                                      const Vec3& dB, SupportQuery& qA, SupportQuery& qB, double floor) {
  const SuperQuadric* sp[2] = {&sA, &sB};
  const Vec3* dp[2] = {&dA, &dB};
  SupportCore c[2];
  support_cores<2>(sp, dp, c);
  SupportQuery* out[2] = {&qA, &qB};
  for (int b = 0; b < 2; ++b) {
    out[b]->point_m = half_extents(*sp[b]).cwiseProduct(c[b].sigma);
    if (!(c[b].h > 0.0)) {
      out[b]->curvature = SupportCurvature{};
      out[b]->h_m = 0.0;
      continue;
    }
    curvature_of(c[b], out[b]->curvature, floor);
    out[b]->h_m = c[b].h;
  }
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
