#include "wearstep/contact/superquadric_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/core/small_angle.hpp"

namespace wearstep {

namespace {

using Mat3 = Eigen::Matrix3d;

// A convex body for the support-function methods: a super-quadric, or a point (shape == nullptr).
struct Body {
  const SuperQuadric* shape = nullptr;
  Vec3 x = Vec3::Zero();  // centre, in the frame of the call (shifted for precision)
  Mat3 R = Mat3::Identity();
};

// World support of a body in direction u: returns H(u) and writes the support point.
double body_support(const Body& b, const Vec3& u, Vec3& p) {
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

double side_support(const Body& b, const Vec3& u, Vec3& p, Side& side) {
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

void evaluate(const Body& A, const Body& B, const Vec3& n, Eval& e) {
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
  superquadric_support_curvature_2(*A.shape, e.sA.d, *B.shape, e.sB.d, qA, qB);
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
void add_side_hessian(const Body& b, const Side& side, const Vec3& t1, const Vec3& t2, SideTangents& st, double& h00,
                      double& h01, double& h11) {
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

double min_half_extent(const SuperQuadric& s) { return std::min({s.a_m, s.b_m, s.c_m}); }
double box_radius(const SuperQuadric& s) { return std::sqrt(s.a_m * s.a_m + s.b_m * s.b_m + s.c_m * s.c_m); }

void tangent_basis(const Vec3& n, Vec3& t1, Vec3& t2) {
  int k = 0;
  if (std::abs(n.y()) < std::abs(n[k])) k = 1;
  if (std::abs(n.z()) < std::abs(n[k])) k = 2;
  t1 = Vec3::Unit(k).cross(n).normalized();
  t2 = n.cross(t1);
}

// Smallest t in (0, len] at which the geodesic cos t n + sin t d crosses a coordinate plane of a
// blocky body's frame (A is probed in -n, B in +n); t = infinity if none. d = (v0 t1 + v1 t2) /
// len, given in each body's frame by its tangents. Components already on a plane (|.| < 1e-10)
// are skipped: the point is there. atan is monotonic, so the nearest crossing is found by its
// tangent and only its angle is computed.
double first_cusp_crossing(const Body& A, const Body& B, const Eval& e, const SideTangents tangents[2],
                           const Eigen::Vector2d& v, double len) {
  double best_a0 = 0.0, best_a1 = 0.0;  // |a0|, |a1| of the nearest crossing (a1 = 0: none yet)
  for (int body = 0; body < 2; ++body) {
    const Body& X = body == 0 ? A : B;
    if (!X.shape || !(X.shape->m > 2.0)) continue;
    const double sign = body == 0 ? -1.0 : 1.0;
    const Vec3& a0 = body == 0 ? e.sA.d : e.sB.d;
    const Vec3 a1 = (sign / len) * (v[0] * tangents[body].r1 + v[1] * tangents[body].r2);
    for (int i = 0; i < 3; ++i) {
      if (std::abs(a0[i]) < 1e-10 || a0[i] * a1[i] >= 0.0) continue;  // moving away from the plane
      // a0 cos t + a1 sin t = 0 at tan t = |a0| / |a1|: nearer if that ratio is smaller.
      if (best_a1 == 0.0 || std::abs(a0[i]) * best_a1 < best_a0 * std::abs(a1[i])) {
        best_a0 = std::abs(a0[i]);
        best_a1 = std::abs(a1[i]);
      }
    }
  }
  if (best_a1 == 0.0) return std::numeric_limits<double>::infinity();
  const double t = std::atan2(best_a0, best_a1);
  return t <= len ? t : std::numeric_limits<double>::infinity();
}

// From a point on the plane w_i = 0 of a blocky body X, the jump along the unit tangent d that
// balances the slope g0 = G . d of f there against the cusp term of X's support function,
// h = h0 + (1/q) h0^(1-q) |w_i|^q + ..., i.e. |eps| = (|g0| / (q K))^(m-1) with K the coefficient of
// |eps|^q. Returns the signed angle (0 if there is nothing to balance).
double cusp_jump(const Body& X, int body, int i, const Vec3& n, const Vec3& d, double g0) {
  const SuperQuadric& S = *X.shape;
  const double sign = body == 0 ? -1.0 : 1.0;
  const double h0 = superquadric_support(S, sign * (X.R.transpose() * n));
  const double rate = std::abs((X.R.transpose() * d)[i]);  // d w_i / d eps, over a_i
  const double a = i == 0 ? S.a_m : (i == 1 ? S.b_m : S.c_m);
  const double q = S.m / (S.m - 1.0);
  const double K = std::pow(h0, 1.0 - q) * std::pow(a * rate, q) / q;
  if (!(K > 0.0) || !(std::abs(g0) > 0.0)) return 0.0;
  const double eps = std::pow(std::abs(g0) / (q * K), S.m - 1.0);
  return g0 < 0.0 ? eps : -eps;
}

struct NewtonResult {
  Eval e;
  int iterations = 0;
  bool converged = false;
  bool separated = false;
  double decrement = std::numeric_limits<double>::infinity();
};

// A direction component that sits on a coordinate plane of a blocky body (where the support
// Hessian is floored) only creeps off it under Newton, by a factor ~m per iteration. When the
// slope of f across that plane is not balanced, jump to where the cusp term balances it (then
// 2^-(m-1) and 4^-(m-1) of that), keeping the first point that lowers f. True if it moved.
bool plane_jump(const Body& A, const Body& B, double L, NewtonResult& r) {
  const Vec3 n = r.e.n;
  const Vec3 G = r.e.pB - r.e.pA;
  for (int body = 0; body < 2; ++body) {
    const Body& X = body == 0 ? A : B;
    if (!X.shape || !(X.shape->m > 2.0)) continue;
    const double sign = body == 0 ? -1.0 : 1.0;
    const Vec3& dl = body == 0 ? r.e.sA.d : r.e.sB.d;  // sign R^T n
    for (int i = 0; i < 3; ++i) {
      if (std::abs(dl[i]) >= 1e-9) continue;
      Vec3 t = sign * X.R.col(i);
      t -= t.dot(n) * n;
      const double tn = t.norm();
      if (!(tn > 1e-6)) continue;
      t /= tn;
      double eps = cusp_jump(X, body, i, n, t, G.dot(t));
      for (int k = 0; k < 3 && std::abs(eps) > 1e-10; ++k, eps *= std::pow(0.5, X.shape->m - 1.0)) {
        if (!(std::abs(eps) < 0.5)) continue;
        Eval jumped;
        evaluate(A, B, (std::cos(eps) * n + std::sin(eps) * t).normalized(), jumped);
        if (jumped.f < r.e.f - 1e-14 * L) {  // a real decrease, not rounding
          r.separated = jumped.f < 0.0;
          r.e = jumped;
          ++r.iterations;
          return true;
        }
      }
    }
  }
  return false;
}

// Damped Newton for min f over unit n: Riemannian Hessian P M P - f P on the tangent plane
// (exponential-map steps), its eigenvalues taken in magnitude and floored, at most 0.5 rad per step,
// Armijo backtracking. Stops on a small Newton decrement g^T H^-1 g / 2 (the predicted remaining
// decrease of f), or at once on f < 0 (separation proven).
NewtonResult newton(const Body& A, const Body& B, const Vec3& n0, double L, const ShapeContactOptions& o) {
  NewtonResult r;
  evaluate(A, B, n0, r.e);
  if (r.e.f < 0.0) {
    r.separated = true;
    return r;
  }
  const double mu = 1e-8 * L;  // smallest curvature allowed in the model (length units)
  for (;;) {
    const Vec3 n = r.e.n;
    Vec3 t1, t2;
    tangent_basis(n, t1, t2);
    const Vec3 G = r.e.pB - r.e.pA;
    const Eigen::Vector2d g(t1.dot(G), t2.dot(G));
    SideTangents tangents[2];
    double h00 = 0.0, h01 = 0.0, h11 = 0.0;
    add_side_hessian(A, r.e.sA, t1, t2, tangents[0], h00, h01, h11);
    add_side_hessian(B, r.e.sB, t1, t2, tangents[1], h00, h01, h11);
    Eigen::Matrix2d H;
    H(0, 0) = h00 - r.e.f;
    H(1, 1) = h11 - r.e.f;
    H(0, 1) = H(1, 0) = h01;
    // The model Hessian is H with its eigenvalues taken in magnitude and floored: always a
    // descent direction and a non-negative decrement, also when the floored face Hessian makes
    // H badly conditioned (the small eigenvalue is then only known to ~1e-16 of the large one).
    // Where both eigenvalues are above the floor (near a minimum, nearly always) that is H
    // itself and the step is the plain 2x2 solve; otherwise it is solved in the eigenbasis.
    const double mean = 0.5 * (H(0, 0) + H(1, 1));
    const double half_diff = 0.5 * (H(0, 0) - H(1, 1));
    const double dev = std::sqrt(half_diff * half_diff + H(0, 1) * H(0, 1));
    const double floor_l = std::max(mu, 1e-10 * std::abs(mean + dev));
    Eigen::Vector2d v;
    if (mean - dev > floor_l) {
      const double det = H(0, 0) * H(1, 1) - H(0, 1) * H(0, 1);
      v = Eigen::Vector2d(H(0, 1) * g[1] - H(1, 1) * g[0], H(0, 1) * g[0] - H(0, 0) * g[1]) / det;
      r.decrement = -0.5 * g.dot(v);
    } else {
      const double th = 0.5 * std::atan2(2.0 * H(0, 1), H(0, 0) - H(1, 1));
      const Eigen::Vector2d e1(std::cos(th), std::sin(th)), e2(-std::sin(th), std::cos(th));
      const double l1 = std::max(std::abs(mean + dev), floor_l), l2 = std::max(std::abs(mean - dev), floor_l);
      const double g1 = e1.dot(g), g2 = e2.dot(g);
      v = -(g1 / l1) * e1 - (g2 / l2) * e2;
      r.decrement = 0.5 * (g1 * g1 / l1 + g2 * g2 / l2);
    }
    if (!std::isfinite(r.decrement)) return r;
    if (r.decrement <= o.tolerance * L) {
      r.converged = true;
      return r;
    }
    if (r.iterations >= o.max_iterations) return r;
    if (plane_jump(A, B, L, r)) {
      if (r.separated) return r;
      continue;
    }
    Vec3 dir = v[0] * t1 + v[1] * t2;
    double len = dir.norm();
    if (len > 0.5) {
      dir *= 0.5 / len;
      v *= 0.5 / len;
      len = 0.5;
    }
    const double slope = g.dot(v);  // directional derivative of f along dir (< 0)
    const Vec3 dhat = dir / len;
    // Where the step crosses a coordinate plane of a blocky body (the middle of a face), f has
    // a cusp: the quadratic model overshoots it and plain backtracking then zigzags across it
    // with linear convergence. So when the full step fails, the crossing point is tried first.
    double t_cross = -1.0;  // not yet computed: only needed when the full step fails
    double s = 1.0;
    bool accepted = false, tried_cross = false;
    Eval trial;
    for (int k = 0; k < 30; ++k, s *= 0.5) {
      for (int pass = 0; pass < 2 && !accepted; ++pass) {
        double t = s * len;
        if (pass == 1) {
          if (tried_cross) break;
          if (t_cross < 0.0) t_cross = first_cusp_crossing(A, B, r.e, tangents, v, len);
          if (!(t_cross < t)) break;
          tried_cross = true;
          t = t_cross;
        }
        const double t2 = t * t;
        const Vec3 nt = t2 <= small_angle_x_max ? (cos_series(t2) * n + (t * sinc_series(t2)) * dhat).normalized()
                                                : (std::cos(t) * n + std::sin(t) * dhat).normalized();
        evaluate(A, B, nt, trial);
        if (trial.f < 0.0) {
          r.e = trial;
          r.separated = true;
          ++r.iterations;
          return r;
        }
        accepted = trial.f <= r.e.f + 1e-4 * (t / len) * slope;
      }
      if (accepted) break;
    }
    if (!accepted) {
      // f cannot be lowered any more at rounding level: near the middle of a blocky face the
      // support point is ill-determined and the decrement stays above the strict tolerance.
      r.converged = r.decrement <= 1e-9 * L;
      return r;
    }
    r.e = trial;
    ++r.iterations;
  }
}

// ---- Expanding polytope on the Minkowski difference D = A - B (support s_D(u) = s_A(u) - s_B(-u)).

class Polytope {
 public:
  static constexpr int kMaxVerts = 192;
  static constexpr int kMaxFaces = 512;
  static constexpr int kMaxEdges = 192;
  struct Face {
    int a, b, c;
    Vec3 n;      // outward unit normal
    double d;    // n . v_a: signed distance of the plane from the origin
    bool alive;
  };

  bool overflow = false;
  int nv = 0, nf = 0;
  Vec3 v[kMaxVerts];
  Face f[kMaxFaces];

  int add_vertex(const Vec3& w) {
    if (nv == kMaxVerts) {
      overflow = true;
      return -1;
    }
    v[nv] = w;
    return nv++;
  }

  void add_face(int a, int b, int c) {
    if (nf == kMaxFaces) compact();
    if (nf == kMaxFaces) {
      overflow = true;
      return;
    }
    Face& F = f[nf++];
    F.a = a;
    F.b = b;
    F.c = c;
    F.alive = true;
    const Vec3 n = (v[b] - v[a]).cross(v[c] - v[a]);
    const double len = n.norm();
    if (len > 0.0) {
      F.n = n / len;
      F.d = F.n.dot(v[a]);
    } else {
      // A sliver: keep it for the topology, never pick it as the closest face.
      F.n = Vec3::Zero();
      F.d = std::numeric_limits<double>::infinity();
    }
  }

  // Adds point w (a support point) and rebuilds the hull around it; false if no face sees it.
  bool expand(const Vec3& w, double eps) {
    const int idx = add_vertex(w);
    if (idx < 0) return false;
    ne_ = 0;
    bool any = false;
    const int nf0 = nf;
    for (int i = 0; i < nf0; ++i) {
      Face& F = f[i];
      if (!F.alive || !(F.n.dot(w - v[F.a]) > eps)) continue;
      F.alive = false;
      any = true;
      toggle(F.a, F.b);
      toggle(F.b, F.c);
      toggle(F.c, F.a);
    }
    if (!any) {
      --nv;
      return false;
    }
    for (int e = 0; e < ne_; ++e) add_face(ea_[e], eb_[e], idx);
    return !overflow;
  }

  int closest_face() const {
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nf; ++i)
      if (f[i].alive && f[i].d < bd) {
        bd = f[i].d;
        best = i;
      }
    return best;
  }

 private:
  int ne_ = 0;
  int ea_[kMaxEdges], eb_[kMaxEdges];

  // Horizon edges: an edge seen from both of its faces cancels.
  void toggle(int a, int b) {
    for (int e = 0; e < ne_; ++e)
      if (ea_[e] == b && eb_[e] == a) {
        --ne_;
        ea_[e] = ea_[ne_];
        eb_[e] = eb_[ne_];
        return;
      }
    if (ne_ == kMaxEdges) {
      overflow = true;
      return;
    }
    ea_[ne_] = a;
    eb_[ne_] = b;
    ++ne_;
  }

  void compact() {
    int k = 0;
    for (int i = 0; i < nf; ++i)
      if (f[i].alive) f[k++] = f[i];
    nf = k;
  }
};

struct EpaResult {
  bool separated = false;
  bool converged = false;
  Vec3 n = Vec3::UnitZ();  // contact normal (from B towards A)
  double gap = std::numeric_limits<double>::infinity();  // upper - lower bound of the overlap
};

EpaResult epa(const Body& A, const Body& B, double L, const ShapeContactOptions& o) {
  EpaResult r;
  auto support = [&](const Vec3& u, Vec3& w) {
    Vec3 pa, pb;
    body_support(A, u, pa);
    body_support(B, -u, pb);
    w = pa - pb;
    return u.dot(w);
  };
  const Mat3& axes = A.shape ? A.R : B.R;
  Vec3 dirs[6], w[6];
  for (int k = 0; k < 3; ++k) {
    dirs[2 * k] = axes.col(k);
    dirs[2 * k + 1] = -axes.col(k);
  }
  double scale = 0.0;
  for (int k = 0; k < 6; ++k) {
    if (support(dirs[k], w[k]) < 0.0) {
      r.separated = true;
      r.converged = true;
      r.n = -dirs[k];
      return r;
    }
    scale = std::max(scale, w[k].norm());
  }
  const double eps = 1e-13 * std::max(scale, L);

  // Start: the tetrahedron of largest extent from the six points, then the other two.
  Polytope P;
  int i0 = 0, i1 = 1;
  int i2 = -1, i3 = -1;
  {
    const Vec3 e01 = (w[i1] - w[i0]).normalized();
    double best = -1.0;
    for (int k = 2; k < 6; ++k) {
      const Vec3 dk = w[k] - w[i0];
      const double dist = (dk - dk.dot(e01) * e01).norm();
      if (dist > best) {
        best = dist;
        i2 = k;
      }
    }
    const Vec3 nrm = (w[i1] - w[i0]).cross(w[i2] - w[i0]);
    best = -1.0;
    for (int k = 2; k < 6; ++k) {
      if (k == i2) continue;
      const double dist = std::abs(nrm.dot(w[k] - w[i0]));
      if (dist > best) {
        best = dist;
        i3 = k;
      }
    }
    const double vol = std::abs(nrm.dot(w[i3] - w[i0]));
    if (!(vol > 1e-12 * scale * scale * scale)) return r;  // degenerate: give up (failed)
  }
  const int ids[4] = {i0, i1, i2, i3};
  for (int k = 0; k < 4; ++k) P.add_vertex(w[ids[k]]);
  const Vec3 centroid = 0.25 * (P.v[0] + P.v[1] + P.v[2] + P.v[3]);
  const int tri[4][3] = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  for (const auto& t : tri) {
    const Vec3 n = (P.v[t[1]] - P.v[t[0]]).cross(P.v[t[2]] - P.v[t[0]]);
    if (n.dot(centroid - P.v[t[0]]) > 0.0)
      P.add_face(t[0], t[2], t[1]);
    else
      P.add_face(t[0], t[1], t[2]);
  }
  for (int k = 2; k < 6; ++k)
    if (k != i2 && k != i3) P.expand(w[k], eps);

  const double tol = o.fallback_tolerance * L;
  for (int it = 0; it < o.max_fallback_iterations && !P.overflow; ++it) {
    const int fi = P.closest_face();
    if (fi < 0) return r;
    const Vec3 u = P.f[fi].n;
    const double d = P.f[fi].d;
    Vec3 s;
    const double h = support(u, s);
    r.n = -u;
    r.gap = h - d;
    if (h < 0.0) {
      r.separated = true;
      r.converged = true;
      return r;
    }
    if (h - d <= tol) {
      r.converged = true;
      return r;
    }
    if (!P.expand(s, eps)) {
      r.converged = d >= 0.0 || h - d <= 1e3 * tol;
      return r;
    }
  }
  return r;
}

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
  // and Newton converges only linearly back. Length 2 marks B's frame (see the header).
  if (flatness(B, e.sB) > flatness(A, e.sA))
    c.warm_start = 2.0 * (B.R.transpose() * e.n);
  else
    c.warm_start = A.R.transpose() * e.n;
}

// Fast method, then the fallback; the shared core of pairs and point-in-particle depths.
// B's frame is the call's origin; `origin` is added back to the reported point.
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

// Brent's minimisation of g on [lo, hi] (golden section with parabolic steps).
template <class G>
double brent_minimise(G&& g, double lo, double hi, double tol, int max_iter, double& g_min) {
  constexpr double golden = 0.3819660112501051;
  double a = lo, b = hi;
  double x = a + golden * (b - a), w = x, v = x;
  double fx = g(x), fw = fx, fv = fx;
  double d = 0.0, e = 0.0;
  for (int it = 0; it < max_iter; ++it) {
    const double xm = 0.5 * (a + b);
    const double tol1 = tol, tol2 = 2.0 * tol;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden_step = true;
    if (std::abs(e) > tol1) {
      double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      const double e_old = e;
      e = d;
      if (std::abs(p) < std::abs(0.5 * q * e_old) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = xm >= x ? tol1 : -tol1;
        golden_step = false;
      }
    }
    if (golden_step) {
      e = x >= xm ? a - x : b - x;
      d = golden * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + (d >= 0.0 ? tol1 : -tol1);
    const double fu = g(u);
    if (fu <= fx) {
      (u >= x ? a : b) = x;
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = u;
      fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = u;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u;
        fv = fu;
      }
    }
  }
  g_min = fx;
  return x;
}

// Minimum of g over [lo, hi]: a scan of n+1 points, then damped Newton from the best of them,
// where g3(x, g, g1, g2) gives g and its first two derivatives (g_round: how far rounding moves
// g). A step that raises g beyond rounding is halved (up to 6 times), one whose predicted
// decrease is below rounding is taken as it is; a step past lo or hi ends the search on that
// end if g rises from it. Newton stops when its step is below tol. It hands over to Brent's
// method between the best point's neighbours where g is not convex at an iterate, no halving
// helps or 12 steps have not converged (then *refined is false; when it is true, g3's last
// call was at the point returned, so callers may keep what it computed there). Brent alone took
// about 25 evaluations after the scan here: the minimum is flat to rounding long before tol, so
// its last steps are golden-section ones. Newton takes 2-4.
template <class G, class G3>
double scan_newton_minimise(G&& g, G3&& g3, double lo, double hi, int n, double tol, double g_round, double& g_min,
                            bool* refined = nullptr) {
  if (refined) *refined = false;
  int best = 0;
  double gb = std::numeric_limits<double>::infinity();
  const double step = (hi - lo) / n;
  for (int k = 0; k <= n; ++k) {
    const double gk = g(lo + k * step);
    if (gk < gb) {
      gb = gk;
      best = k;
    }
  }
  const double a = lo + std::max(0, best - 1) * step, b = lo + std::min(n, best + 1) * step;
  double x = lo + best * step, gx, g1, g2;
  g3(x, gx, g1, g2);  // (g3's g may differ from g's by rounding: the comparisons below use g3's)
  for (int it = 0; it < 12; ++it) {
    if (!(g2 > 0.0)) break;
    double d = -g1 / g2;
    if (!(std::abs(d) > tol)) {
      g_min = gx;
      if (refined) *refined = true;
      return x;
    }
    if (!(-0.5 * g1 * d > g_round) && x + d >= a && x + d <= b) {
      // The decrease is below rounding, so g cannot judge the step; g1 and g2 still can (the
      // step is the model's, near its minimum): take it.
      x += d;
      g3(x, gx, g1, g2);
      continue;
    }
    bool accepted = false;
    for (int half = 0; half < 7 && !accepted; ++half, d *= 0.5) {
      const double xn = x + d;
      if (!(xn >= a && xn <= b)) {
        const double end = xn < a ? a : b;
        if (half == 0 && (end == lo || end == hi)) {
          double ge, g1e, g2e;
          g3(end, ge, g1e, g2e);
          if (ge <= gx + g_round && (end == lo ? g1e >= 0.0 : g1e <= 0.0)) {
            g_min = ge;
            if (refined) *refined = true;
            return end;
          }
        }
        continue;
      }
      double gn, g1n, g2n;
      g3(xn, gn, g1n, g2n);
      if (gn <= gx + g_round) {
        x = xn;
        gx = gn;
        g1 = g1n;
        g2 = g2n;
        accepted = true;
      }
    }
    if (!accepted) break;
  }
  double gm;
  const double xb = brent_minimise(g, a, b, tol, 100, gm);
  if (gm <= gb) {
    g_min = gm;
    return xb;
  }
  g_min = gb;
  return lo + best * step;
}

// r^T H r for a support query's factored Hessian H (SupportCurvature), r in the body frame:
// coef (sum diag_i w_i^2 - (sigma . w)^2) with w = (a, b, c) * r.
double support_quadratic_form(const SuperQuadric& A, const SupportCurvature& k, const Vec3& r) {
  const Vec3 w = Vec3(A.a_m, A.b_m, A.c_m).cwiseProduct(r);
  const double sw = k.sigma.dot(w);
  return k.coef * (k.diag.dot(w.cwiseProduct(w)) - sw * sw);
}

// Which triangle features the search may skip (the mesh knows that flat ones are never genuine).
struct FeatureMask {
  bool edge[3] = {true, true, true};    // ab, bc, ca
  bool vertex[3] = {true, true, true};  // a, b, c
};

// R: the particle's rotation matrix (of q normalised); r_bound: its bounding radius.
ShapeContact triangle_contact(const SuperQuadric& A, const Vec3& x, const Mat3& R, double r_bound, const Vec3& a_m,
                              const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& o, const FeatureMask& mask,
                              TriangleFeature& feature) {
  ShapeContact best;
  feature = TriangleFeature::face;
  const Body bA{&A, Vec3::Zero(), R};
  const Vec3 v[3] = {a_m - x, b_m - x, c_m - x};  // relative to the particle centre
  Vec3 N = (v[1] - v[0]).cross(v[2] - v[0]);
  const double n2 = N.norm();
  if (!(n2 > 0.0)) return best;
  N /= n2;
  const double L = min_half_extent(A);

  // Face: deepest point in -N, inside test on its projection.
  Vec3 pA;
  const double f_face = body_support(bA, -N, pA) + N.dot(v[0]);
  if (!(f_face > 0.0)) return best;  // the particle lies wholly in front of the plane
  {
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      const Vec3& p0 = v[k];
      const Vec3& p1 = v[(k + 1) % 3];
      if ((p1 - p0).cross(pA - p0).dot(N) < 0.0) inside = false;
    }
    if (inside) {
      best.touching = true;
      best.overlap_m = f_face;
      best.normal = N;
      best.point_m = x + pA + 0.5 * f_face * N;
      best.warm_start = R.transpose() * N;
      return best;
    }
  }

  double f_best = std::numeric_limits<double>::infinity();
  Vec3 n_best = N, p_best = Vec3::Zero();
  // Edges: normals n(theta) = cos theta N + sin theta u across the edge, theta in [0, pi].
  for (int k = 0; k < 3; ++k) {
    if (!mask.edge[k]) continue;
    const Vec3& p0 = v[k];
    const Vec3& p1 = v[(k + 1) % 3];
    const Vec3& opp = v[(k + 2) % 3];
    const Vec3 e = p1 - p0;
    const double e2 = e.squaredNorm();
    const double t0 = std::clamp(-p0.dot(e) / e2, 0.0, 1.0);
    if ((p0 + t0 * e).norm() > r_bound) continue;  // the segment misses the bounding sphere
    Vec3 u = e.cross(N).normalized();
    if (u.dot(opp - p0) > 0.0) u = -u;
    auto f_edge = [&](double th) {
      const Vec3 n = std::cos(th) * N + std::sin(th) * u;
      Vec3 p;
      return body_support(bA, -n, p) + n.dot(p0);
    };
    // With s the support point in -n (relative to the centre): f = n . (p0 - s),
    // f' = n' . (p0 - s), f'' = n'^T R H R^T n' - f (n'' = -n; H the support Hessian).
    Vec3 s_last;  // the support point (from the centre) of f_edge3's last evaluation
    auto f_edge3 = [&](double th, double& f, double& f1, double& f2) {
      const double c = std::cos(th), sn = std::sin(th);
      const Vec3 n = c * N + sn * u, dn = c * u - sn * N;
      Vec3 sl;
      SupportCurvature k;
      superquadric_support_curvature(A, R.transpose() * (-n), sl, k);
      s_last = R * sl;
      const Vec3 gap = p0 - s_last;
      f = n.dot(gap);
      f1 = dn.dot(gap);
      f2 = support_quadratic_form(A, k, R.transpose() * dn) - f;
    };
    double fe;
    bool refined = false;
    const double th = scan_newton_minimise(f_edge, f_edge3, 0.0, pi, 8, 1e-10, 1e-15 * r_bound, fe, &refined);
    if (!(fe > 0.0)) {
      // The edge is the triangle's support along n(theta), so f < 0 there separates the two.
      best.overlap_m = fe;
      best.normal = std::cos(th) * N + std::sin(th) * u;
      best.warm_start = R.transpose() * best.normal;
      feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::edge_ab) + k);
      return best;
    }
    // A minimum at theta = 0 or pi is the front or back face's, not the edge's.
    if (th < 1e-8 || th > pi - 1e-8 || fe >= f_best) continue;
    const Vec3 n = std::cos(th) * N + std::sin(th) * u;
    Vec3 p = s_last;  // where Newton converged, its last evaluation was at th
    if (!refined) body_support(bA, -n, p);
    const double t = (p - p0).dot(e) / e2;
    if (t < 0.0 || t > 1.0) continue;  // the minimum belongs to a vertex
    f_best = fe;
    n_best = n;
    p_best = p;
    feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::edge_ab) + k);
  }
  // Vertices inside the particle: their depth (pair method with B a point).
  for (int k = 0; k < 3; ++k) {
    if (!mask.vertex[k]) continue;
    const Vec3 vl = R.transpose() * v[k];
    if (superquadric_inside_outside(A, vl) >= 1.0) continue;
    const Body bP{nullptr, v[k], Mat3::Identity()};
    const double vn = v[k].norm();
    const Vec3 n0 = vn > 0.0 ? Vec3(-v[k] / vn) : Vec3(N);
    const ShapeContact cv = solve(bA, bP, n0, L, o, Vec3::Zero());
    if (!cv.touching || cv.overlap_m >= f_best) continue;
    const Vec3& n = cv.normal;
    if (n.dot(v[(k + 1) % 3] - v[k]) > 0.0 || n.dot(v[(k + 2) % 3] - v[k]) > 0.0) continue;  // outside its cone
    f_best = cv.overlap_m;
    n_best = n;
    p_best = v[k] - cv.overlap_m * n;
    feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::vertex_a) + k);
    best.iterations = cv.iterations;
    best.used_fallback = cv.used_fallback;
    best.failed = cv.failed;
    best.residual = cv.residual;
  }
  if (std::isfinite(f_best)) {
    best.touching = true;
    best.overlap_m = f_best;
    best.normal = n_best;
    best.point_m = x + p_best + 0.5 * f_best * n_best;
    best.warm_start = R.transpose() * n_best;
  }
  return best;
}

}  // namespace

void count_contact(ContactCounters& counters, const ShapeContact& c) {
  ++counters.evaluated;
  counters.touching += c.touching ? 1 : 0;
  counters.fast_iterations += c.iterations;
  counters.fallbacks += c.used_fallback ? 1 : 0;
  counters.failures += c.failed ? 1 : 0;
  counters.worst_residual = std::max(counters.worst_residual, c.residual);
}

ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA, const Quat& qA, const SuperQuadric& B,
                                       const Vec3& xB, const Quat& qB, const ShapeContactOptions& o,
                                       const Vec3* warm_start, ContactCounters* counters) {
  return superquadric_pair_contact(A, xA, qA.normalized().toRotationMatrix(), B, xB, qB.normalized().toRotationMatrix(),
                                   o, warm_start, counters);
}

ShapeContact superquadric_pair_contact(const SuperQuadric& A, const Vec3& xA, const Mat3& RA, const SuperQuadric& B,
                                       const Vec3& xB, const Mat3& RB, const ShapeContactOptions& o,
                                       const Vec3* warm_start, ContactCounters* counters) {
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
    c.warm_start = RA.transpose() * c.normal;
    if (counters) count_contact(*counters, c);
    return c;
  }
  // The box test only pays for pairs without a warm start: one with a warm start was searched
  // last step, is close, and is settled faster by Newton from its warm start (see the header).
  const bool warm = warm_start && warm_start->allFinite() && warm_start->squaredNorm() > 0.0;
  if (!warm && boxes_separated(Vec3(A.a_m, A.b_m, A.c_m), RA, Vec3(B.a_m, B.b_m, B.c_m), RB, -d)) return c;
  const Body bA{&A, d, RA};
  const Body bB{&B, Vec3::Zero(), RB};
  const double L = std::min(min_half_extent(A), min_half_extent(B));
  Vec3 n0 = Vec3::UnitZ();
  const double dn = d.norm();
  if (warm)
    n0 = ((warm_start->squaredNorm() > 2.0 ? RB : RA) * *warm_start).normalized();  // length 2: B's frame
  else if (dn > 0.0)
    n0 = cold_start(bA, bB, d / dn);
  c = solve(bA, bB, n0, L, o, xB);
  if (counters) count_contact(*counters, c);
  return c;
}

Vec3 warm_start_step(const Vec3& before, const Vec3& after) {
  return same_warm_start_frame(before, after) ? Vec3(after - before) : Vec3::Zero();
}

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
  c.warm_start = R.transpose() * n;
  return c;
}

bool superquadric_cylinder_may_touch(const SuperQuadric& A, const Vec3& x, const Mat3& R, double r_bound,
                                     double cylinder_radius_m) {
  const double rho2 = x.x() * x.x() + x.y() * x.y();
  if (!(rho2 > 0.0)) return true;
  const double rho = std::sqrt(rho2);
  const Vec3 u(x.x() / rho, x.y() / rho, 0.0);
  // |p_xy|^2 = rho^2 + 2 rho (u . s) + |s_xy|^2 for the point p = x + s; u . s <= h_u, |s| <= r.
  const double h_u = superquadric_support(A, R.transpose() * u);
  const double reach2 = rho2 + 2.0 * rho * h_u + r_bound * r_bound;
  return !(reach2 * (1.0 + 1e-12) < cylinder_radius_m * cylinder_radius_m);  // (a margin for rounding)
}

ShapeContact superquadric_cylinder_inner_contact(const SuperQuadric& A, const Vec3& x, const Quat& q,
                                                 double bowl_radius_m) {
  ShapeContact c;
  const double r_bound = superquadric_bounding_radius_m(A);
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
  c.warm_start = Rt * c.normal;
  return c;
}

ShapeContact superquadric_triangle_contact(const SuperQuadric& A, const Vec3& x, const Quat& q, const Vec3& a_m,
                                           const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& o,
                                           TriangleFeature* feature) {
  TriangleFeature f;
  const ShapeContact c = triangle_contact(A, x, q.normalized().toRotationMatrix(), superquadric_bounding_radius_m(A), a_m,
                                         b_m, c_m, o, FeatureMask{}, f);
  if (feature) *feature = f;
  return c;
}

namespace {

Vec3 row(const MatrixX3d& V, int i) { return V.row(i).transpose(); }

Vec3 triangle_normal(const MatrixX3d& V, const MatrixX3i& F, int t) {
  const Vec3 a = row(V, F(t, 0));
  return (row(V, F(t, 1)) - a).cross(row(V, F(t, 2)) - a).normalized();
}

// Every triangle around vertex vi has the same normal (the vertex lies inside a flat region).
// adj.normal must be filled.
bool vertex_is_flat(const MeshAdjacency& adj, int vi, const Vec3& N) {
  for (int e = adj.vert_start[vi]; e < adj.vert_start[vi + 1]; ++e)
    if (adj.normal[static_cast<std::size_t>(adj.vert_tri[e])].dot(N) < 1.0 - 1e-12) return false;
  return true;
}

// The other triangle on edge (va, vb) has the same normal. adj.normal must be filled.
bool edge_is_flat(const MatrixX3i& F, const MeshAdjacency& adj, int t, int va, int vb, const Vec3& N) {
  for (int e = adj.vert_start[va]; e < adj.vert_start[va + 1]; ++e) {
    const int s = adj.vert_tri[e];
    if (s == t) continue;
    if (F(s, 0) != vb && F(s, 1) != vb && F(s, 2) != vb) continue;
    return adj.normal[static_cast<std::size_t>(s)].dot(N) >= 1.0 - 1e-12;
  }
  return false;  // a boundary edge: keep it
}

}  // namespace

MeshAdjacency build_mesh_adjacency(const MatrixX3d& V, const MatrixX3i& F) {
  MeshAdjacency adj;
  const int nv = static_cast<int>(V.rows());
  adj.vert_start.assign(nv + 1, 0);
  for (int t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int vi = F(t, k);
      if (vi < 0 || vi >= nv) throw Error("mesh: vertex index out of range in triangle " + std::to_string(t));
      ++adj.vert_start[vi + 1];
    }
  for (int v = 0; v < nv; ++v) adj.vert_start[v + 1] += adj.vert_start[v];
  adj.vert_tri.assign(adj.vert_start[nv], 0);
  std::vector<std::int32_t> fill(adj.vert_start.begin(), adj.vert_start.end() - 1);
  for (int t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) adj.vert_tri[fill[F(t, k)]++] = t;
  adj.normal.resize(static_cast<std::size_t>(F.rows()));
  for (int t = 0; t < F.rows(); ++t) adj.normal[static_cast<std::size_t>(t)] = triangle_normal(V, F, t);
  adj.flat.assign(static_cast<std::size_t>(F.rows()), 0);
  for (int t = 0; t < F.rows(); ++t) {
    const Vec3& N = adj.normal[static_cast<std::size_t>(t)];
    std::uint8_t bits = 0;
    for (int k = 0; k < 3; ++k) {
      if (edge_is_flat(F, adj, t, F(t, k), F(t, (k + 1) % 3), N)) bits |= static_cast<std::uint8_t>(1 << k);
      if (vertex_is_flat(adj, F(t, k), N)) bits |= static_cast<std::uint8_t>(1 << (3 + k));
    }
    adj.flat[static_cast<std::size_t>(t)] = bits;
  }
  return adj;
}

namespace {

// No vertex of a triangle around vertex vi lies further along n than vi itself.
bool extreme_at(const MatrixX3d& V, const MatrixX3i& F, const MeshAdjacency& adj, int vi, const Vec3& n) {
  const Vec3 p = row(V, vi);
  for (int e = adj.vert_start[vi]; e < adj.vert_start[vi + 1]; ++e) {
    const int s = adj.vert_tri[e];
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = row(V, F(s, k)) - p;
      if (n.dot(d) > 1e-7 * d.norm()) return false;
    }
  }
  return true;
}

// Mesh vertex ids of a contact's feature; returns how many (3 face, 2 edge, 1 vertex).
int feature_vertices(const MatrixX3i& F, const SuperquadricMeshContact& c, int out[3]) {
  const int k = static_cast<int>(c.feature);
  const int t = c.triangle;
  if (c.feature == TriangleFeature::face) {
    for (int i = 0; i < 3; ++i) out[i] = F(t, i);
    return 3;
  }
  if (k <= static_cast<int>(TriangleFeature::edge_ca)) {
    const int e = k - static_cast<int>(TriangleFeature::edge_ab);
    out[0] = F(t, e);
    out[1] = F(t, (e + 1) % 3);
    return 2;
  }
  out[0] = F(t, k - static_cast<int>(TriangleFeature::vertex_a));
  return 1;
}

int feature_dimension(TriangleFeature f) {
  if (f == TriangleFeature::face) return 2;
  return static_cast<int>(f) <= static_cast<int>(TriangleFeature::edge_ca) ? 1 : 0;
}

// Which of two merged candidates of different features speaks for the contact: the deeper one;
// within 1e-9 relative, the higher-dimensional feature (face, edge, vertex); then the lower triangle.
bool replaces(const SuperquadricMeshContact& c, const SuperquadricMeshContact& o) {
  const double dc = c.contact.overlap_m, d_o = o.contact.overlap_m;
  if (std::abs(dc - d_o) > 1e-9 * std::max(dc, d_o)) return dc > d_o;
  const int kc = feature_dimension(c.feature), ko = feature_dimension(o.feature);
  if (kc != ko) return kc > ko;
  return c.triangle < o.triangle;
}

}  // namespace

int superquadric_mesh_contacts(const SuperQuadric& A, const Vec3& x, const Quat& q, const MatrixX3d& V,
                               const MatrixX3i& F, const MeshAdjacency& adj, const std::int32_t* candidates,
                               int n_candidates, SuperquadricMeshContact* out, int max_out,
                               const ShapeContactOptions& o, ContactCounters* counters) {
  if (adj.normal.size() != static_cast<std::size_t>(F.rows()) || adj.flat.size() != adj.normal.size())
    throw Error("super-quadric mesh contact: the mesh adjacency was built for another mesh");
  const double r_bound = superquadric_bounding_radius_m(A);
  const Mat3 R = q.normalized().toRotationMatrix();
  const int n_tri = candidates ? n_candidates : static_cast<int>(F.rows());
  int n_out = 0;
  for (int ci = 0; ci < n_tri; ++ci) {
    const int t = candidates ? candidates[ci] : ci;
    const int vi[3] = {F(t, 0), F(t, 1), F(t, 2)};
    const Vec3 a = row(V, vi[0]), b = row(V, vi[1]), c = row(V, vi[2]);
    // Cheap rejection: the triangle's box and plane against the bounding sphere.
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    const Vec3 gap = (lo - x).cwiseMax(x - hi).cwiseMax(Vec3::Zero());
    if (gap.squaredNorm() > r_bound * r_bound) continue;
    const Vec3& N = adj.normal[static_cast<std::size_t>(t)];
    if (std::abs(N.dot(x - a)) > r_bound) continue;
    FeatureMask mask;
    const std::uint8_t flat = adj.flat[static_cast<std::size_t>(t)];
    for (int k = 0; k < 3; ++k) {
      mask.edge[k] = (flat & (1 << k)) == 0;
      mask.vertex[k] = (flat & (1 << (3 + k))) == 0;
    }
    TriangleFeature feature;
    const ShapeContact sc = triangle_contact(A, x, R, r_bound, a, b, c, o, mask, feature);
    if (counters) count_contact(*counters, sc);
    if (!sc.touching) continue;
    // Genuine: the feature is extreme along n for the mesh around it too.
    const int fk = static_cast<int>(feature);
    bool genuine = true;
    if (fk >= static_cast<int>(TriangleFeature::edge_ab) && fk <= static_cast<int>(TriangleFeature::edge_ca)) {
      const int k = fk - static_cast<int>(TriangleFeature::edge_ab);
      genuine = extreme_at(V, F, adj, vi[k], sc.normal) && extreme_at(V, F, adj, vi[(k + 1) % 3], sc.normal);
    } else if (fk >= static_cast<int>(TriangleFeature::vertex_a)) {
      genuine = extreme_at(V, F, adj, vi[fk - static_cast<int>(TriangleFeature::vertex_a)], sc.normal);
    }
    if (!genuine) continue;
    // Merge with an earlier genuine candidate: same normal, and the same place or touching
    // features (a vertex on an edge that carries the contact, say).
    const SuperquadricMeshContact cand{t, feature, sc};
    int cv[3];
    const int ncv = feature_vertices(F, cand, cv);
    bool merged = false;
    for (int j = 0; j < n_out; ++j) {
      const ShapeContact& oc = out[j].contact;
      if ((oc.normal - sc.normal).norm() > 1e-6) continue;
      int ov[3];
      const int nov = feature_vertices(F, out[j], ov);
      int shared = 0;
      for (int p = 0; p < ncv; ++p)
        for (int r = 0; r < nov; ++r) shared += cv[p] == ov[r] ? 1 : 0;
      if (shared == 0 && (oc.point_m - sc.point_m).norm() > 1e-6 * r_bound) continue;
      merged = true;
      if (shared == ncv && shared == nov) {
        // The same mesh feature from another triangle: the lowest triangle owns it.
        if (t < out[j].triangle) out[j] = cand;
      } else if (replaces(cand, out[j])) {
        out[j] = cand;
      }
      break;
    }
    if (merged) continue;
    if (n_out == max_out) throw Error("super-quadric mesh contact: more than " + std::to_string(max_out) + " contacts");
    out[n_out++] = SuperquadricMeshContact{t, feature, sc};
  }
  std::sort(out, out + n_out,
            [](const SuperquadricMeshContact& l, const SuperquadricMeshContact& r) { return l.triangle < r.triangle; });
  return n_out;
}

}  // namespace wearstep
