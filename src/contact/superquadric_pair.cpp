// Contact of two super-quadrics: cheap rejections, the start of the search, and the driver that
// runs Newton and, where it does not converge, the polytope fallback and its polish.
#include "wearstep/contact/superquadric_pair.hpp"

#include <algorithm>
#include <cmath>

#include "superquadric_search.hpp"

namespace wearstep {

namespace sq_detail {

namespace {

// Start without history: of the centre line and the face normals of A and of B closest to it,
// the one with the least f (blocky particles mostly touch face first).
Vec3 cold_start(const Body& A, const Body& B, const Vec3& centre_line) {
  Vec3 best = centre_line;
  Vec3 p;
  double f_best = body_support(A, -best, p) + body_support(B, best, p);
  for (const Body* X : {&A, &B}) {
    if (!X->shape || !(X->shape->m > 2.0)) continue;
    const Vec3 c = X->R.transpose() * centre_line;
    int k = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(c[i]) > std::abs(c[k])) k = i;
    const Vec3 n = (c[k] < 0.0 ? -1.0 : 1.0) * X->R.col(k);
    const double f = body_support(A, -n, p) + body_support(B, n, p);
    if (f < f_best) {
      f_best = f;
      best = n;
    }
  }
  return best;
}

// How flat a body is where f was evaluated: the largest entry of its support Hessian's diagonal
// (coef diag_i a_i^2), i.e. about the largest radius of curvature at its deepest point; 0 for a
// point. Near the middle of a blocky face it grows without bound.
double flatness(const Body& X, const Side& side) {
  if (!X.shape) return 0.0;
  const Vec3 a(X.shape->a_m, X.shape->b_m, X.shape->c_m);
  return side.k.coef * side.k.diag.cwiseProduct(a.cwiseProduct(a)).maxCoeff();
}

void fill_contact(ShapeContact& c, const Eval& e, const Vec3& origin, const Body& A, const Body& B) {
  c.overlap_m = e.f;
  c.touching = e.f > 0.0;
  c.normal = e.n;
  c.point_m = origin + 0.5 * (e.pA + e.pB);
  // The normal follows the flatter body as the two turn (a face lying on the other body's
  // edge or corner), so the next search starts best from it in that body's frame: where the
  // flatter one is a blocky face, a start from the other frame lands across the face's cusp
  // and Newton converges only linearly back.
  if (flatness(B, e.sB) > flatness(A, e.sA))
    c.warm_start = WarmStart{B.R.transpose() * e.n, WarmStartFrame::body_b};
  else
    c.warm_start = WarmStart{A.R.transpose() * e.n, WarmStartFrame::body_a};
}

}  // namespace

ShapeContact solve(const Body& A, const Body& B, const Vec3& n0, double L, const ShapeContactOptions& o,
                   const Vec3& origin) {
  ShapeContact c;
  const NewtonResult nr = newton(A, B, n0, L, o);
  c.iterations = nr.iterations;
  if (nr.separated || nr.converged) {
    fill_contact(c, nr.e, origin, A, B);
    c.residual = nr.separated ? 0.0 : nr.decrement / L;
    if (nr.separated) c.touching = false;
    return c;
  }
  c.used_fallback = true;
  const EpaResult er = epa(A, B, L, o);
  if (er.separated) {
    Eval e;
    evaluate(A, B, er.n, e);
    fill_contact(c, e, origin, A, B);
    c.touching = false;
    c.overlap_m = std::min(e.f, 0.0);
    return c;
  }
  // Polish the polytope's normal by Newton; keep whichever is lower (f is an upper bound of the
  // overlap at any n).
  Eval ee;
  evaluate(A, B, er.n, ee);
  NewtonResult pr;
  if (o.polish_fallback) {
    ShapeContactOptions polish = o;
    polish.max_iterations = std::max(o.max_iterations, 20);
    pr = newton(A, B, er.converged ? er.n : nr.e.n, L, polish);
    if (pr.separated) {
      fill_contact(c, pr.e, origin, A, B);
      c.touching = false;
      return c;
    }
  }
  if (o.polish_fallback && pr.converged && pr.e.f <= ee.f + 1e-12 * L) {
    fill_contact(c, pr.e, origin, A, B);
    c.residual = pr.decrement / L;
  } else if (er.converged) {
    fill_contact(c, ee, origin, A, B);
    c.residual = er.gap / L;
  } else {
    // Neither converged: the lowest f seen is still an upper bound of the overlap.
    const Eval& best = o.polish_fallback && pr.e.f <= ee.f ? pr.e : ee;
    fill_contact(c, best, origin, A, B);
    c.residual = std::isfinite(er.gap) ? er.gap / L : 1.0;
    c.failed = true;
  }
  if (!(c.residual <= o.failure_residual)) c.failed = true;
  return c;
}

}  // namespace sq_detail

using namespace sq_detail;

namespace {

double box_radius(const SuperQuadric& s) { return std::sqrt(s.a_m * s.a_m + s.b_m * s.b_m + s.c_m * s.c_m); }

// Separating-axis test of the two oriented boxes [-a,a]x[-b,b]x[-c,c] (Gottschalk's 15 axes).
bool boxes_separated(const Vec3& eA, const Mat3& RA, const Vec3& eB, const Mat3& RB, const Vec3& xB_minus_xA) {
  const Mat3 R = RA.transpose() * RB;
  const Vec3 t = RA.transpose() * xB_minus_xA;
  Mat3 AR;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) AR(i, j) = std::abs(R(i, j)) + 1e-12;
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > eA[i] + eB.dot(AR.row(i))) return true;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > eA.dot(AR.col(j)) + eB[j]) return true;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = eA[i1] * AR(i2, j) + eA[i2] * AR(i1, j);
      const double rb = eB[j1] * AR(i, j2) + eB[j2] * AR(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return true;
    }
  }
  return false;
}

}  // namespace

ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA, const Quat& qA, const SuperQuadric& B,
                                       const Vec3& xB, const Quat& qB, const ShapeContactOptions& o,
                                       const WarmStart* warm_start, ContactCounters* counters) {
  return superquadric_pair_contact(A, xA, qA.normalized().toRotationMatrix(), B, xB, qB.normalized().toRotationMatrix(),
                                   o, warm_start, counters);
}

ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA, const Mat3& RA, const SuperQuadric& B,
                                       const Vec3& xB, const Mat3& RB, const ShapeContactOptions& o,
                                       const WarmStart* warm_start, ContactCounters* counters) {
  ShapeContact c;
  const Vec3 d = xA - xB;  // work relative to B's centre: positions far from the origin lose no digits
  const double r_sum = box_radius(A) + box_radius(B);
  if (d.squaredNorm() >= r_sum * r_sum) return c;
  if (is_sphere(A) && is_sphere(B)) {
    // Two spheres: the closed form (what the Newton method also converges to at once).
    const double dn = d.norm();
    c.normal = dn > 0.0 ? Vec3(d / dn) : Vec3::UnitZ();
    c.overlap_m = A.a_m + B.a_m - dn;
    c.touching = c.overlap_m > 0.0;
    c.point_m = xA - (A.a_m - 0.5 * c.overlap_m) * c.normal;
    c.warm_start = WarmStart{RA.transpose() * c.normal, WarmStartFrame::body_a};
    if (counters) count_contact(*counters, c);
    return c;
  }
  // The box test only pays for pairs without a warm start: one with a warm start was searched
  // last step, is close, and is settled faster by Newton from its warm start (see the header).
  const bool warm = warm_start && warm_start->normal.allFinite() && !warm_start->empty();
  if (!warm && boxes_separated(Vec3(A.a_m, A.b_m, A.c_m), RA, Vec3(B.a_m, B.b_m, B.c_m), RB, -d)) return c;
  const Body bA{&A, d, RA};
  const Body bB{&B, Vec3::Zero(), RB};
  const double L = std::min(min_half_extent(A), min_half_extent(B));
  Vec3 n0 = Vec3::UnitZ();
  const double dn = d.norm();
  if (warm)
    n0 = ((warm_start->frame == WarmStartFrame::body_b ? RB : RA) * warm_start->normal).normalized();
  else if (dn > 0.0)
    n0 = cold_start(bA, bB, d / dn);
  c = solve(bA, bB, n0, L, o, xB);
  if (counters) count_contact(*counters, c);
  return c;
}

Vec3 warm_start_step(const WarmStart& before, const WarmStart& after) {
  return same_warm_start_frame(before, after) ? Vec3(after.normal - before.normal) : Vec3::Zero();
}

}  // namespace wearstep
