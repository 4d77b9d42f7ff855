#pragma once
// Shared by the super-quadric contact tests (tests/contact/test_superquadric_*.cpp): random
// shapes and pairs, quadrature, sampled surfaces and derivative-free direction searches, the
// independent references the Newton / polytope methods are checked against.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>


#include "wearstep/contact/blade_grid.hpp"
#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/physics/contact_law.hpp"
#include "wearstep/physics/contact_point.hpp"
#include "wearstep/shape/superquadric.hpp"

namespace wearstep::sq_test {

using Mat3 = Eigen::Matrix3d;

inline Quat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Quat q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q;
}

inline Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec3 v(g(rng), g(rng), g(rng));
  return v.normalized();
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

inline double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Tanh-sinh quadrature on [0, 1]: copes with the (1 - u^m)^(1/m) end-point singularities.
template <class F>
inline double tanh_sinh(F&& f) {
  const double h = 1.0 / 32.0;
  double sum = 0.0;
  for (int k = -128; k <= 128; ++k) {
    const double t = k * h;
    const double s = 0.5 * pi * std::sinh(t);
    const double e = std::exp(2.0 * s);
    const double one_minus_x = 1.0 / (1.0 + e);  // 1 - x, with x = (1 + tanh s) / 2
    const double x = e / (1.0 + e);
    const double ch = std::cosh(s);
    const double w = 0.25 * pi * std::cosh(t) / (ch * ch);
    if (x <= 0.0 || one_minus_x <= 0.0) continue;
    sum += w * f(x, one_minus_x);
  }
  return h * sum;
}

// Surface point of the standard parametrisation (eta in [-pi/2, pi/2], omega in [-pi, pi]).
inline Vec3 surface_point(const SuperQuadric& s, double eta, double omega) {
  auto sp = [&](double c) { return (c < 0.0 ? -1.0 : 1.0) * std::pow(std::abs(c), 2.0 / s.m); };
  return {s.a_m * sp(std::cos(eta) * std::cos(omega)), s.b_m * sp(std::cos(eta) * std::sin(omega)),
          s.c_m * sp(std::sin(eta))};
}

// How far the particle (centre x, rotation Rm) reaches past the cylinder of radius R about the z
// axis, by sampling its surface on an N x 2N grid of the parametrisation (negative: inside).
inline double sampled_cylinder_depth(const SuperQuadric& s, const Vec3& x, const Mat3& Rm, double R, int N) {
  double depth = -1e300;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; j < 2 * N; ++j) {
      const Vec3 p = x + Rm * surface_point(s, -0.5 * pi + pi * i / N, -pi + pi * j / N);
      depth = std::max(depth, std::hypot(p.x(), p.y()) - R);
    }
  return depth;
}

// ---- Independent reference for the penetration depth: a direction search with no derivatives.
// A Fibonacci sphere picks the basin, then Nelder-Mead refines down to a simplex of step_min; a
// second start from the best grid direction away from the first answer guards against a second
// basin.
struct Ref {
  double f = 0.0;
  Vec3 n = Vec3::UnitZ();
};

template <class F>
inline Ref minimise_over_directions(F&& f, int K, double step_min, int starts = 2) {
  Ref r;
  r.f = std::numeric_limits<double>::infinity();
  const double golden_angle = pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < K; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / K;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Vec3 n(rho * std::cos(k * golden_angle), rho * std::sin(k * golden_angle), z);
    const double v = f(n);
    if (v < r.f) {
      r.f = v;
      r.n = n;
    }
  }
  // Nelder-Mead in the gnomonic chart about the current answer, restarted twice with a
  // smaller simplex (it adapts to the long curved valleys of blocky shapes, where a fixed
  // pattern search crawls).
  auto nelder_mead = [&](Ref r, double size) {
    for (int restart = 0; restart < 3; ++restart, size *= 0.1) {
      const Vec3 n0 = r.n;
      const Vec3 t1 = (std::abs(n0.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n0).normalized();
      const Vec3 t2 = n0.cross(t1);
      auto dir = [&](const Eigen::Vector2d& u) { return Vec3((n0 + u.x() * t1 + u.y() * t2).normalized()); };
      Eigen::Vector2d u[3] = {Eigen::Vector2d::Zero(), Eigen::Vector2d(size, 0), Eigen::Vector2d(0, size)};
      double fu[3] = {r.f, f(dir(u[1])), f(dir(u[2]))};
      for (int it = 0; it < 3000; ++it) {
        int o[3] = {0, 1, 2};
        std::sort(o, o + 3, [&](int p, int q) { return fu[p] < fu[q]; });
        const int ib = o[0], im = o[1], iw = o[2];
        if (std::max((u[im] - u[ib]).norm(), (u[iw] - u[ib]).norm()) < step_min) break;
        const Eigen::Vector2d c = 0.5 * (u[ib] + u[im]);
        const Eigen::Vector2d ur = c + (c - u[iw]);
        const double fr = f(dir(ur));
        if (fr < fu[ib]) {
          const Eigen::Vector2d ue = c + 2.0 * (c - u[iw]);
          const double fe = f(dir(ue));
          if (fe < fr) {
            u[iw] = ue;
            fu[iw] = fe;
          } else {
            u[iw] = ur;
            fu[iw] = fr;
          }
        } else if (fr < fu[im]) {
          u[iw] = ur;
          fu[iw] = fr;
        } else {
          const Eigen::Vector2d uc = fr < fu[iw] ? Eigen::Vector2d(c + 0.5 * (ur - c)) : Eigen::Vector2d(c + 0.5 * (u[iw] - c));
          const double fc = f(dir(uc));
          if (fc < std::min(fr, fu[iw])) {
            u[iw] = uc;
            fu[iw] = fc;
          } else {
            for (int k : {im, iw}) {
              u[k] = u[ib] + 0.5 * (u[k] - u[ib]);
              fu[k] = f(dir(u[k]));
            }
          }
        }
      }
      const int ib = fu[0] <= fu[1] ? (fu[0] <= fu[2] ? 0 : 2) : (fu[1] <= fu[2] ? 1 : 2);
      if (fu[ib] < r.f) r = Ref{fu[ib], dir(u[ib])};
    }
    return r;
  };
  auto local_search = [&](const Ref& r) { return nelder_mead(r, std::sqrt(4.0 * pi / K)); };
  Ref best = local_search(r);
  // Second start: the best grid direction more than 30 degrees from the first answer.
  if (starts > 1) {
    Ref other;
    other.f = std::numeric_limits<double>::infinity();
    for (int k = 0; k < K; ++k) {
      const double z = 1.0 - (2.0 * k + 1.0) / K;
      const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Vec3 n(rho * std::cos(k * golden_angle), rho * std::sin(k * golden_angle), z);
      if (n.dot(best.n) > std::cos(pi / 6)) continue;
      const double v = f(n);
      if (v < other.f) {
        other.f = v;
        other.n = n;
      }
    }
    if (std::isfinite(other.f)) {
      const Ref r2 = local_search(other);
      if (r2.f < best.f) best = r2;
    }
  }
  return best;
}

inline double pair_f(const SuperQuadric& A, const Vec3& xA, const Mat3& RA, const SuperQuadric& B, const Vec3& xB,
              const Mat3& RB, const Vec3& n) {
  return superquadric_support(A, RA.transpose() * (-n)) + superquadric_support(B, RB.transpose() * n) - n.dot(xA - xB);
}

inline Ref reference_pair(const SuperQuadric& A, const Vec3& xA, const Quat& qA, const SuperQuadric& B, const Vec3& xB,
                   const Quat& qB, int K = 1500, double step_min = 1e-11, int starts = 2) {
  const Mat3 RA = qA.toRotationMatrix(), RB = qB.toRotationMatrix();
  return minimise_over_directions([&](const Vec3& n) { return pair_f(A, xA, RA, B, xB, RB, n); }, K, step_min,
                                  starts);
}

struct Pair {
  SuperQuadric A, B;
  Vec3 xA, xB;
  Quat qA, qB;
  Ref ref;
};

// Random pair with a small overlap: place A along a random direction where the extents along it
// just touch, then move it in by the target overlap, correcting with the reference twice.
inline Pair random_pair(std::mt19937_64& rng, double m_max, double aspect_min) {
  Pair p;
  auto shape = [&](double a) {
    return SuperQuadric{a, a * uniform(rng, aspect_min, 1.0), a * uniform(rng, aspect_min, 1.0), uniform(rng, 2.0, m_max)};
  };
  p.A = shape(1.0);
  p.B = shape(uniform(rng, 0.5, 2.0));
  p.qA = random_quat(rng);
  p.qB = random_quat(rng);
  p.xB = Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  const Vec3 u = random_unit(rng);
  const Mat3 RA = p.qA.toRotationMatrix(), RB = p.qB.toRotationMatrix();
  const double t0 = superquadric_support(p.A, RA.transpose() * (-u)) + superquadric_support(p.B, RB.transpose() * u);
  const double a_min = std::min({p.A.a_m, p.A.b_m, p.A.c_m, p.B.a_m, p.B.b_m, p.B.c_m});
  const double target = a_min * std::pow(10.0, uniform(rng, -4.0, -1.7));
  double t = t0;
  for (int k = 0; k < 3; ++k) {
    p.xA = p.xB + t * u;
    const Ref r = reference_pair(p.A, p.xA, p.qA, p.B, p.xB, p.qB, k < 2 ? 400 : 1500, k < 2 ? 1e-6 : 1e-11, k < 2 ? 1 : 2);
    p.ref = r;
    if (k == 2) break;
    t -= (target - r.f) / std::max(0.2, r.n.dot(u));
  }
  return p;
}

inline double min_half_extent(const Pair& p) { return std::min({p.A.a_m, p.A.b_m, p.A.c_m, p.B.a_m, p.B.b_m, p.B.c_m}); }


// Minimum of f over [lo, hi] by a dense scan, then golden-section search between the best
// sample's neighbours: no derivatives and nothing shared with the contact code's searches.
template <class F>
double dense_scan_minimum(F&& f, double lo, double hi, int n) {
  double best = std::numeric_limits<double>::infinity(), xb = lo;
  const double st = (hi - lo) / n;
  for (int k = 0; k <= n; ++k) {
    const double v = f(lo + k * st);
    if (v < best) {
      best = v;
      xb = lo + k * st;
    }
  }
  double a = std::max(lo, xb - st), b = std::min(hi, xb + st);
  for (int it = 0; it < 120; ++it) {
    const double m1 = a + 0.381966 * (b - a), m2 = a + 0.618034 * (b - a);
    if (f(m1) < f(m2))
      b = m2;
    else
      a = m1;
  }
  return std::min(best, f(0.5 * (a + b)));
}

}  // namespace wearstep::sq_test
