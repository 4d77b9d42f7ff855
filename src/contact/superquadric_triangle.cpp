// A super-quadric against one triangle: the face, then a 1-D search across each edge, then the
// depth of each vertex inside the particle; the least f of the features kept.
#include "wearstep/contact/superquadric_triangle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "superquadric_line_search.hpp"
#include "superquadric_search.hpp"

namespace wearstep {

namespace sq_detail {

namespace {

constexpr int edge_scan_points = 8;  // intervals of the edge search's first scan over [0, pi]

// The segment p0 p1 (relative to the particle centre) comes within r_bound of the centre.
bool edge_in_reach(const Vec3& p0, const Vec3& p1, double r_bound) {
  const Vec3 e = p1 - p0;
  const double t0 = std::clamp(-p0.dot(e) / e.squaredNorm(), 0.0, 1.0);
  return !((p0 + t0 * e).norm() > r_bound);
}

// The edge function f(theta) = n . p0 - h(-n), n = cos theta N + sin theta u: the triangle's
// support along n (its edge p0 p1) against the particle's.
inline double edge_f_along(const Body& bA, const Vec3& n, const Vec3& p0, Vec3* point = nullptr) {
  Vec3 p;
  const double f = body_support(bA, -n, p) + n.dot(p0);
  if (point) *point = p;
  return f;
}
inline double edge_f(const Body& bA, const Vec3& N, const Vec3& u, const Vec3& p0, double th) {
  return edge_f_along(bA, std::cos(th) * N + std::sin(th) * u, p0);
}

// The scan's angles over [0, pi], as scan_newton_minimise computes them, and their cosines and
// sines (for the bounds, and for the exact values at the scan's directions: the same numbers
// edge_f computes from the angle, without its cosine and sine).
inline double edge_scan_angle(int j) { return 0.0 + j * ((pi - 0.0) / edge_scan_points); }
struct ScanDirections {
  double cos[edge_scan_points + 1], sin[edge_scan_points + 1];
};
const ScanDirections& scan_directions() {
  static const ScanDirections sd = [] {
    ScanDirections d;
    for (int j = 0; j <= edge_scan_points; ++j) {
      d.cos[j] = std::cos(edge_scan_angle(j));
      d.sin[j] = std::sin(edge_scan_angle(j));
    }
    return d;
  }();
  return sd;
}

// The values of a scan g[0..n] at directions n_j, g_j = h(-n_j) + n_j . p0, that can hold its
// least: those not yet known are evaluated, the one with the lowest bound below first, until
// every bound left exceeds the least value found; the rest hold +infinity (their values exceed
// the least, so a search that starts from the scan's least is the same as with every value
// evaluated). Each evaluation's support point s is a point of the particle, so it bounds every
// other value too: h(-n_j) >= -n_j . s, g_j >= n_j . (p0 - s) (less `margin` for rounding).
template <class Eval>
void scan_least(double* g, double* lower, const bool* known, const Vec3* n_dir, const Vec3& p0, double margin, int n,
                Eval&& eval) {
  double least = std::numeric_limits<double>::infinity();
  bool open[edge_scan_points + 1];
  for (int j = 0; j <= n; ++j) {
    open[j] = !known[j];
    if (known[j]) least = std::min(least, g[j]);
  }
  for (;;) {
    int next = -1;
    for (int j = 0; j <= n; ++j)
      if (open[j] && (next < 0 || lower[j] < lower[next])) next = j;
    if (next < 0) return;
    if (lower[next] > least) {
      for (int j = 0; j <= n; ++j)
        if (open[j]) g[j] = std::numeric_limits<double>::infinity();
      return;
    }
    Vec3 s;
    g[next] = eval(next, s);
    open[next] = false;
    least = std::min(least, g[next]);
    const Vec3 gap = p0 - s;
    for (int j = 0; j <= n; ++j)
      if (open[j]) lower[j] = std::max(lower[j], n_dir[j].dot(gap) - margin);
  }
}

}  // namespace

Vec3 edge_outward(const Vec3& p0, const Vec3& p1, const Vec3& opp, const Vec3& N) {
  Vec3 u = (p1 - p0).cross(N).normalized();
  if (u.dot(opp - p0) > 0.0) u = -u;
  return u;
}

// R: the particle's rotation matrix (of q normalised); r_bound: its bounding radius.
ShapeContact triangle_contact(const SuperQuadric& A, const Vec3& x, const Mat3& R, double r_bound, const Vec3& a_m,
                              const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& o, const FeatureMask& mask,
                              TriangleFeature& feature, TriangleShortcuts* shortcuts) {
  ShapeContact best;
  feature = TriangleFeature::face;
  const Body bA{&A, Vec3::Zero(), R};
  const Vec3 v[3] = {a_m - x, b_m - x, c_m - x};  // relative to the particle centre
  Vec3 N = (v[1] - v[0]).cross(v[2] - v[0]);
  const double n2 = N.norm();
  if (!(n2 > 0.0)) return best;
  N /= n2;
  const double L = min_half_extent(A);

  // Face: the particle wholly in front of the plane by a bound (then also by the support).
  if (shortcuts) {
    const double margin = 1e-12 * r_bound;  // (rounding of the bounds and of the support)
    if (superquadric_support_upper_bound(A, shortcuts->bound, R.transpose() * (-N)) + N.dot(v[0]) <= -margin)
      return best;
    if (shortcuts->face_cached &&
        shortcuts->face_h + (shortcuts->face_u + N).norm() * r_bound * (1.0 + 1e-12) + N.dot(v[0]) <= -margin)
      return best;
  }
  // Apart along a direction that separated an earlier triangle of the call from the particle
  // (before the face query: a particle certified apart has no contact, and the face query's
  // inside test would not know it).
  if (shortcuts) {
    const double margin = 1e-9 * r_bound;
    for (int i = 0; i < shortcuts->n_separating; ++i) {
      const Vec3& n = shortcuts->separating_n[i];
      if (shortcuts->separating_h[i] + std::max({n.dot(v[0]), n.dot(v[1]), n.dot(v[2])}) < -margin) return best;
    }
  }
  // Face: deepest point in -N, inside test on its projection.
  Vec3 pA;
  const double h_face = body_support(bA, -N, pA);
  const double f_face = h_face + N.dot(v[0]);
  if (shortcuts) {
    shortcuts->face_cached = true;
    shortcuts->face_u = -N;
    shortcuts->face_h = h_face;
  }
  if (!(f_face > 0.0)) {  // the particle lies wholly in front of the plane
    if (shortcuts) shortcuts->add_separating(N, h_face);
    return best;
  }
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
      best.warm_start = WarmStart{R.transpose() * N, WarmStartFrame::body_a};
      return best;
    }
  }

  // Edges the search below visits, apart at a direction of their scan (TriangleShortcuts): first
  // the bound at the scan's inner directions of every such edge, then exact values at the scan's
  // directions, the ones the bound ranks first first. Those values are the scan's own (same
  // directions, same arithmetic), so a search that is still needed starts from them.
  // The edges searched: not masked, and within the bounding sphere; u: across each, outward.
  bool eligible[3] = {false, false, false};
  Vec3 u_edge[3];
  for (int k = 0; k < 3; ++k) {
    if (!mask.edge[k] || !edge_in_reach(v[k], v[(k + 1) % 3], r_bound)) continue;
    eligible[k] = true;
    u_edge[k] = edge_outward(v[k], v[(k + 1) % 3], v[(k + 2) % 3], N);
  }
  // A scan value's bound below spares its evaluation where the value can neither separate (a
  // bound at or above -margin) nor be the scan's least (a bound above the least value found): the
  // scan then holds +infinity there, which the search never starts from, so the searches and
  // their results are the same as with every value evaluated. The bound is the support's lower
  // bound, raised by every support point s of the particle known so far (the face query's, the
  // scan's own): h(-n) >= -n . s.
  double scan[3][edge_scan_points + 1];
  double scan_lower[3][edge_scan_points + 1];
  Vec3 scan_n[3][edge_scan_points + 1];
  const double point_margin = 1e-12 * r_bound;  // (rounding of a support point's bound)
  bool known[3][edge_scan_points + 1];
  bool scanned[3] = {false, false, false};
  const ScanDirections& sd = scan_directions();
  if (shortcuts) {
    const double margin = 1e-9 * r_bound;
    double f_bound[3][edge_scan_points + 1];
    for (int k = 0; k < 3; ++k) {
      if (!eligible[k]) continue;
      for (int j = 1; j <= edge_scan_points; ++j) {
        const Vec3 n = sd.cos[j] * N + sd.sin[j] * u_edge[k];
        const Vec3 d = R.transpose() * (-n);
        f_bound[k][j] = superquadric_support_upper_bound(A, shortcuts->bound, d) + n.dot(v[k]);
        if (f_bound[k][j] < -margin) {
          shortcuts->add_separating(n, f_bound[k][j] - n.dot(v[k]));
          return best;
        }
        // (The face query's support point pA bounds it too.)
        scan_lower[k][j] = std::max(superquadric_support_lower_bound(A, shortcuts->bound, d) + n.dot(v[k]),
                                    n.dot(v[k] - pA) - point_margin);
        scan_n[k][j] = n;
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (!eligible[k]) continue;
      int order[edge_scan_points];
      for (int j = 1; j <= edge_scan_points; ++j) order[j - 1] = j;
      std::sort(order, order + edge_scan_points, [&](int i, int j) { return f_bound[k][i] < f_bound[k][j]; });
      for (int j = 0; j <= edge_scan_points; ++j) known[k][j] = false;
      for (const int j : order) {
        if (!(scan_lower[k][j] < -margin)) continue;  // it cannot separate: evaluated if the search needs it
        const Vec3 n = sd.cos[j] * N + sd.sin[j] * u_edge[k];
        Vec3 s;
        scan[k][j] = edge_f_along(bA, n, v[k], &s);
        known[k][j] = true;
        if (scan[k][j] < -margin) {
          shortcuts->add_separating(n, scan[k][j] - n.dot(v[k]));
          return best;
        }
        for (int r = 1; r <= edge_scan_points; ++r)  // (its support point bounds the others)
          if (!known[k][r]) scan_lower[k][r] = std::max(scan_lower[k][r], scan_n[k][r].dot(v[k] - s) - point_margin);
      }
      scan[k][0] = h_face + N.dot(v[k]);  // (theta = 0: the face query's direction, exactly)
      known[k][0] = true;
      scanned[k] = true;
    }
  }

  double f_best = std::numeric_limits<double>::infinity();
  Vec3 n_best = N, p_best = Vec3::Zero();
  // Edges: normals n(theta) = cos theta N + sin theta u across the edge, theta in [0, pi]. The
  // search over the whole half circle either finds a direction that separates the particle from
  // the triangle (then the triangle has no contact at all) or the edge's least overlap, which
  // counts only inside the edge's normal cone. An edge with no cone (concave, or flat) can only
  // separate; that matters only where another feature of the triangle would touch, so those
  // edges are searched after the vertices, and only then (the result is the same: separated, or
  // the other features' contact).
  // Returns false where the edge separates the two (best then says so).
  auto search_edge = [&](int k) {
    const Vec3& p0 = v[k];
    const Vec3& p1 = v[(k + 1) % 3];
    const Vec3 e = p1 - p0;
    const double e2 = e.squaredNorm();
    const Vec3& u = u_edge[k];
    auto f_edge = [&](double th) { return edge_f(bA, N, u, p0, th); };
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
    if (scanned[k]) {
      // The rest of the scan that can hold its least value.
      scan_least(scan[k], scan_lower[k], known[k], scan_n[k], v[k], point_margin, edge_scan_points,
                 [&](int j, Vec3& s) { return edge_f_along(bA, sd.cos[j] * N + sd.sin[j] * u_edge[k], v[k], &s); });
    }
    // (A value at or below 0 separates the two: the search stops at the first one.)
    double th =
        scan_newton_minimise(f_edge, f_edge3, 0.0, pi, edge_scan_points, 1e-10, 1e-15 * r_bound, fe, &refined,
                             scanned[k] ? scan[k] : nullptr, 0.0);
    const double cone = mask.edge_cone_rad[k];
    if (fe > 0.0 && th > cone) {
      // The least overlap lies beyond the edge's normal cone, where the mesh's support is another
      // feature: the edge's own is the least over its cone (none for a concave or flat edge; one
      // at the cone's end is the other face's).
      if (!(cone > 1e-8)) return true;
      // Its scan: theta = 0 is the face query's value (as above), then the cone's end (where the
      // least mostly lies: the least beyond the cone came down towards it), the rest as far as it
      // can hold the least (with bounds below at the scan's own directions).
      double cone_scan[edge_scan_points + 1] = {};
      if (scanned[k]) {
        const double step = (cone - 0.0) / edge_scan_points;  // (scan_newton_minimise's points)
        double lower[edge_scan_points + 1];
        bool have[edge_scan_points + 1];
        Vec3 dirs[edge_scan_points + 1];
        Vec3 s_end;  // the cone end's support point: with the face query's, it bounds the others
        const double t_end = 0.0 + edge_scan_points * step;
        cone_scan[edge_scan_points] = edge_f_along(bA, std::cos(t_end) * N + std::sin(t_end) * u, p0, &s_end);
        cone_scan[0] = scan[k][0];
        for (int j = 0; j <= edge_scan_points; ++j) {
          const double t = 0.0 + j * step;
          dirs[j] = std::cos(t) * N + std::sin(t) * u;
          lower[j] = std::max({superquadric_support_lower_bound(A, shortcuts->bound, R.transpose() * (-dirs[j])) +
                                   dirs[j].dot(p0),
                               dirs[j].dot(p0 - pA) - point_margin, dirs[j].dot(p0 - s_end) - point_margin});
          have[j] = j == 0 || j == edge_scan_points;
        }
        scan_least(cone_scan, lower, have, dirs, p0, point_margin, edge_scan_points,
                   [&](int j, Vec3& s) { return edge_f_along(bA, dirs[j], p0, &s); });
      }
      th = scan_newton_minimise(f_edge, f_edge3, 0.0, cone, edge_scan_points, 1e-10, 1e-15 * r_bound, fe, &refined,
                                scanned[k] ? cone_scan : nullptr, 0.0);
      if (fe > 0.0 && th > cone - 1e-8) return true;
    }
    if (!(fe > 0.0)) {
      // The edge is the triangle's support along n(theta), so f < 0 there separates the two.
      best = ShapeContact{};
      best.overlap_m = fe;
      best.normal = std::cos(th) * N + std::sin(th) * u;
      best.warm_start = WarmStart{R.transpose() * best.normal, WarmStartFrame::body_a};
      feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::edge_ab) + k);
      if (shortcuts) shortcuts->add_separating(best.normal, fe - best.normal.dot(p0));
      return false;
    }
    // A minimum at theta = 0 or pi is the front or back face's, not the edge's.
    if (th < 1e-8 || th > pi - 1e-8 || fe >= f_best) return true;
    const Vec3 n = std::cos(th) * N + std::sin(th) * u;
    Vec3 p = s_last;  // where Newton converged, its last evaluation was at th
    if (!refined) body_support(bA, -n, p);
    const double t = (p - p0).dot(e) / e2;
    if (t < 0.0 || t > 1.0) return true;  // the minimum belongs to a vertex
    const auto edge_feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::edge_ab) + k);
    if (mask.genuine && !mask.genuine(mask.context, edge_feature, n)) return true;
    f_best = fe;
    n_best = n;
    p_best = p;
    feature = edge_feature;
    return true;
  };
  bool deferred[3] = {false, false, false};
  for (int k = 0; k < 3; ++k) {
    if (!eligible[k]) continue;  // masked, or the segment misses the bounding sphere
    if (!(mask.edge_cone_rad[k] > 1e-8)) {
      deferred[k] = true;
      continue;
    }
    if (!search_edge(k)) return best;
  }
  // Vertices inside the particle: their depth (pair method with B a point).
  for (int k = 0; k < 3; ++k) {
    if (!mask.vertex[k]) continue;
    const Vec3 vl = R.transpose() * v[k];
    if (shortcuts) {
      const Vec3 t(vl.x() / A.a_m, vl.y() / A.b_m, vl.z() / A.c_m);
      if (t.cwiseAbs().maxCoeff() > 1.0 + 1e-9) continue;  // outside the box
      const double ke = shortcuts->bound.ellipsoid;
      if (t.squaredNorm() > ke * ke * (1.0 + 1e-9)) continue;  // outside the bounding ellipsoid
    }
    if (superquadric_inside_outside(A, vl) >= 1.0) continue;
    const Body bP{nullptr, v[k], Mat3::Identity()};
    const double vn = v[k].norm();
    const Vec3 n0 = vn > 0.0 ? Vec3(-v[k] / vn) : Vec3(N);
    const auto vertex_feature = static_cast<TriangleFeature>(static_cast<int>(TriangleFeature::vertex_a) + k);
    // The vertex's own normals: within its cone on this triangle and genuine for the mesh.
    auto vertex_normal = [&](const Vec3& n) {
      return !(n.dot(v[(k + 1) % 3] - v[k]) > 0.0 || n.dot(v[(k + 2) % 3] - v[k]) > 0.0) &&
             (!mask.genuine || mask.genuine(mask.context, vertex_feature, n));
    };
    ShapeContact cv = solve(bA, bP, n0, L, o, Vec3::Zero());
    if (mask.genuine && cv.touching && !vertex_normal(cv.normal)) {
      // A vertex deep in the particle has several least depths; the one found from the centre's
      // direction is often a way out sideways, through the back of the mesh. Search again from
      // the triangle's normal, inside the vertex's normals.
      const ShapeContact again = solve(bA, bP, N, L, o, Vec3::Zero());
      if (again.touching) cv = again;
    }
    if (!cv.touching || cv.overlap_m >= f_best) continue;
    const Vec3& n = cv.normal;
    if (!vertex_normal(n)) continue;  // outside its cone, or not genuine
    f_best = cv.overlap_m;
    n_best = n;
    p_best = v[k] - cv.overlap_m * n;
    feature = vertex_feature;
    best.iterations = cv.iterations;
    best.used_fallback = cv.used_fallback;
    best.failed = cv.failed;
    best.residual = cv.residual;
  }
  if (std::isfinite(f_best)) {
    // (A cone-less edge never carries the contact, so it leaves f_best and feature as they are.)
    for (int k = 0; k < 3; ++k)
      if (deferred[k] && !search_edge(k)) return best;
    best.touching = true;
    best.overlap_m = f_best;
    best.normal = n_best;
    best.point_m = x + p_best + 0.5 * f_best * n_best;
    best.warm_start = WarmStart{R.transpose() * n_best, WarmStartFrame::body_a};
  }
  return best;
}

}  // namespace sq_detail

using namespace sq_detail;

ShapeContact superquadric_triangle_contact(const SuperQuadric& A, const Vec3& x, const Quat& q, const Vec3& a_m,
                                           const Vec3& b_m, const Vec3& c_m, const ShapeContactOptions& o,
                                           TriangleFeature* feature) {
  TriangleFeature f;
  const ShapeContact c = triangle_contact(A, x, q.normalized().toRotationMatrix(), superquadric_bounding_radius_m(A), a_m,
                                         b_m, c_m, o, FeatureMask{}, f);
  if (feature) *feature = f;
  return c;
}

}  // namespace wearstep
