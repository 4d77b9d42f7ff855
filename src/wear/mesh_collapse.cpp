// Local remesh of a worn blade by edge collapse: vertices removed where wear has crowded them,
// with the feature edges, the worn surface and the original surface kept.
#include "wearstep/wear/mesh_collapse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "mesh_input.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/geometry/mesh_measures.hpp"

namespace wearstep {

using wear_detail::area_vector;
using wear_detail::check_indices;
using wear_detail::cos_between;
using wear_detail::edge_key;

namespace {

using Tri = std::array<std::int32_t, 3>;

class Collapser {
 public:
  Collapser(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V0, const MeshFeatures& features,
            const EdgeCollapseOptions& o)
      : o_(o), kind_(features.kind), ridge_nb_(features.ridge_neighbours) {
    const auto nv = static_cast<std::size_t>(V.rows()), nf = static_cast<std::size_t>(F.rows());
    X_.resize(nv);
    X0_.resize(nv);
    for (std::size_t i = 0; i < nv; ++i) {
      X_[i] = V.row(static_cast<Eigen::Index>(i)).transpose();
      X0_[i] = V0.row(static_cast<Eigen::Index>(i)).transpose();
    }
    T_.resize(nf);
    vt_.resize(nv);
    for (std::size_t t = 0; t < nf; ++t)
      for (int k = 0; k < 3; ++k) {
        T_[t][static_cast<std::size_t>(k)] = F(static_cast<Eigen::Index>(t), k);
        vt_[static_cast<std::size_t>(F(static_cast<Eigen::Index>(t), k))].push_back(static_cast<std::int32_t>(t));
      }
    alive_t_.assign(nf, 1);
    alive_v_.assign(nv, 1);
    dest_.assign(nf, -1);
    for (const auto& e : features.feature_edges) feature_.insert(edge_key(e[0], e[1]));
    cos_feature_ = std::cos(features.feature_angle_deg * pi / 180.0);
    cos_turn_ = std::cos(o.max_turn_deg * pi / 180.0);
  }

  void run(const std::vector<std::array<std::int32_t, 2>>& candidates) {
    for (const auto& e : candidates) {
      if (try_edge(e[0], e[1]))
        ++report_.collapses;
      else
        ++report_.refused;
    }
  }

  CollapsedMesh finish(const MatrixX3d& V, const MatrixX3i& F) {
    CollapsedMesh out;
    out.report = report_;
    out.report.triangles_removed = 2 * report_.collapses;
    out.report.min_quality_before = min_triangle_quality(V, F);
    const double volume_before = mesh_volume_m3(V, F);
    const std::size_t nv = X_.size(), nf = T_.size();
    out.vertex_map.assign(nv, -1);
    std::int32_t n = 0;
    for (std::size_t i = 0; i < nv; ++i)
      if (alive_v_[i]) out.vertex_map[i] = n++;
    out.V_m.resize(n, 3);
    out.V_original_m.resize(n, 3);
    for (std::size_t i = 0; i < nv; ++i)
      if (alive_v_[i]) {
        out.V_m.row(out.vertex_map[i]) = X_[i].transpose();
        out.V_original_m.row(out.vertex_map[i]) = X0_[i].transpose();
      }
    std::vector<std::int32_t> new_index(nf, -1);
    std::int32_t m = 0;
    for (std::size_t t = 0; t < nf; ++t)
      if (alive_t_[t]) new_index[t] = m++;
    out.F.resize(m, 3);
    for (std::size_t t = 0; t < nf; ++t)
      if (alive_t_[t])
        for (int k = 0; k < 3; ++k)
          out.F(new_index[t], k) = out.vertex_map[static_cast<std::size_t>(T_[t][static_cast<std::size_t>(k)])];
    out.triangle_map.resize(nf);
    out.triangle_removed.resize(nf);
    for (std::size_t t = 0; t < nf; ++t) {
      std::size_t u = t;
      while (!alive_t_[u]) u = static_cast<std::size_t>(dest_[u]);  // dest_ always points at a later survivor
      out.triangle_map[t] = new_index[u];
      out.triangle_removed[t] = alive_t_[t] ? 0 : 1;
    }
    out.report.min_quality_after = min_triangle_quality(out.V_m, out.F);
    out.report.volume_change_m3 = mesh_volume_m3(out.V_m, out.F) - volume_before;
    return out;
  }

 private:
  EdgeCollapseOptions o_;
  std::vector<Vec3> X_, X0_;
  std::vector<Tri> T_;
  std::vector<std::vector<std::int32_t>> vt_;  // vertex -> live triangles
  std::vector<std::uint8_t> alive_t_, alive_v_;
  std::vector<std::int32_t> dest_;
  std::vector<VertexKind> kind_;
  std::vector<std::array<std::int32_t, 2>> ridge_nb_;
  std::set<std::uint64_t> feature_;
  double cos_feature_ = 0.0, cos_turn_ = 0.0;
  EdgeCollapseReport report_;

  bool is_feature(std::int32_t a, std::int32_t b) const { return feature_.count(edge_key(a, b)) != 0; }

  std::set<std::int32_t> neighbours(std::int32_t v) const {
    std::set<std::int32_t> n;
    for (const std::int32_t t : vt_[static_cast<std::size_t>(v)])
      for (const std::int32_t w : T_[static_cast<std::size_t>(t)])
        if (w != v) n.insert(w);
    return n;
  }
  std::set<std::int32_t> feature_neighbours(std::int32_t v) const {
    std::set<std::int32_t> n;
    for (const std::int32_t w : neighbours(v))
      if (is_feature(v, w)) n.insert(w);
    return n;
  }
  std::vector<std::int32_t> edge_triangles(std::int32_t a, std::int32_t b) const {
    std::vector<std::int32_t> e;
    for (const std::int32_t t : vt_[static_cast<std::size_t>(a)]) {
      const Tri& f = T_[static_cast<std::size_t>(t)];
      if (f[0] == b || f[1] == b || f[2] == b) e.push_back(t);
    }
    return e;
  }
  static std::int32_t third(const Tri& f, std::int32_t a, std::int32_t b) {
    for (const std::int32_t w : f)
      if (w != a && w != b) return w;
    return -1;
  }
  bool straight_ridge(std::int32_t v) const {
    const auto& nb = ridge_nb_[static_cast<std::size_t>(v)];
    if (nb[0] < 0 || nb[1] < 0) return false;
    const Vec3 p = X0_[static_cast<std::size_t>(v)];
    return cos_between(p - X0_[static_cast<std::size_t>(nb[0])], X0_[static_cast<std::size_t>(nb[1])] - p) >= 1.0 - 1e-12;
  }

  // A proposed collapse: remove r, keep k at worn p / original p0.
  struct Plan {
    std::int32_t r = -1, k = -1;
    Vec3 p, p0;
    double q = -1.0;
    double dvol = 0.0;
  };

  bool try_edge(std::int32_t a, std::int32_t b) {
    const auto nv = static_cast<std::int32_t>(X_.size());
    if (a < 0 || b < 0 || a >= nv || b >= nv || a == b) return false;
    if (!alive_v_[static_cast<std::size_t>(a)] || !alive_v_[static_cast<std::size_t>(b)]) return false;
    if (edge_triangles(a, b).size() != 2) return false;
    std::vector<Plan> plans;
    const Vec3 mid = 0.5 * (X_[static_cast<std::size_t>(a)] + X_[static_cast<std::size_t>(b)]);
    const Vec3 mid0 = 0.5 * (X0_[static_cast<std::size_t>(a)] + X0_[static_cast<std::size_t>(b)]);
    for (const auto& [r, k] : {std::pair(a, b), std::pair(b, a)}) {
      const VertexKind kr = kind_[static_cast<std::size_t>(r)], kk = kind_[static_cast<std::size_t>(k)];
      if (kr == VertexKind::corner) continue;
      if (kr == VertexKind::ridge && !(is_feature(r, k) && straight_ridge(r))) continue;
      plans.push_back({r, k, X_[static_cast<std::size_t>(k)], X0_[static_cast<std::size_t>(k)]});
      const bool both_face = kr == VertexKind::face && kk == VertexKind::face;
      const bool one_ridge = kr == VertexKind::ridge && kk == VertexKind::ridge && straight_ridge(k);
      if ((both_face || one_ridge) && r == a) plans.push_back({r, k, mid, mid0});  // once: it is symmetric
    }
    Plan best;
    for (Plan& p : plans)
      if (evaluate(p) && p.q > best.q) best = p;
    if (best.r < 0) return false;
    apply(best);
    return true;
  }

  // Whether the plan passes every check; sets its ring quality and volume change.
  bool evaluate(Plan& plan) const {
    const std::int32_t r = plan.r, k = plan.k;
    const std::vector<std::int32_t> gone = edge_triangles(r, k);
    const std::int32_t c = third(T_[static_cast<std::size_t>(gone[0])], r, k);
    const std::int32_t d = third(T_[static_cast<std::size_t>(gone[1])], r, k);
    if (c == d) return false;
    // Manifold: the ends share exactly the two opposite vertices, which keep three neighbours.
    std::set<std::int32_t> nr = neighbours(r), nk = neighbours(k), common;
    std::set_intersection(nr.begin(), nr.end(), nk.begin(), nk.end(), std::inserter(common, common.end()));
    if (common != std::set<std::int32_t>{c, d}) return false;
    if (neighbours(c).size() <= 3 || neighbours(d).size() <= 3) return false;
    // A corner c or d, or any vertex next to both ends: its feature edges to r and k merge.
    for (const std::int32_t w : {c, d})
      if (is_feature(w, r) && is_feature(w, k)) return false;

    const auto pos = [&](std::int32_t v) { return v == r || v == k ? plan.p : X_[static_cast<std::size_t>(v)]; };
    const auto pos0 = [&](std::int32_t v) { return v == r || v == k ? plan.p0 : X0_[static_cast<std::size_t>(v)]; };
    const auto old = [&](std::int32_t v) { return X_[static_cast<std::size_t>(v)]; };
    const auto old0 = [&](std::int32_t v) { return X0_[static_cast<std::size_t>(v)]; };
    // Changed triangles: r's (it becomes k) and k's (where k moves), less the two that go.
    std::set<std::int32_t> changed(vt_[static_cast<std::size_t>(r)].begin(), vt_[static_cast<std::size_t>(r)].end());
    changed.insert(vt_[static_cast<std::size_t>(k)].begin(), vt_[static_cast<std::size_t>(k)].end());
    double q_before = std::numeric_limits<double>::infinity();
    for (const std::int32_t t : changed) {
      const Tri& f = T_[static_cast<std::size_t>(t)];
      q_before = std::min(q_before, triangle_quality(old(f[0]), old(f[1]), old(f[2])));
    }
    double q_after = std::numeric_limits<double>::infinity(), dvol = 0.0, area = 0.0;
    for (const std::int32_t t : changed) {
      const Tri& f = T_[static_cast<std::size_t>(t)];
      const Vec3 a0 = old(f[0]), b0 = old(f[1]), c0 = old(f[2]);
      const double det_old = a0.dot(b0.cross(c0));
      if (t == gone[0] || t == gone[1]) {
        dvol -= det_old / 6.0;
        continue;
      }
      const Vec3 p = pos(f[0]), q = pos(f[1]), s = pos(f[2]);
      const Vec3 av = area_vector(p, q, s), av_old = area_vector(a0, b0, c0);
      const Vec3 av0 = area_vector(pos0(f[0]), pos0(f[1]), pos0(f[2]));
      const Vec3 av0_old = area_vector(old0(f[0]), old0(f[1]), old0(f[2]));
      if (!(av.dot(av_old) > 0.0 && av.dot(av0) > 0.0 && cos_between(av0, av0_old) >= 1.0 - 1e-12 &&
            cos_between(av, av_old) >= cos_turn_ && av.norm() >= o_.min_area_fraction * av0.norm()))
        return false;
      q_after = std::min(q_after, triangle_quality(p, q, s));
      dvol += (p.dot(q.cross(s)) - det_old) / 6.0;
      area += av.norm();
    }
    if (!(q_after >= std::min(o_.min_quality, q_before))) return false;
    const double length = (old(r) - old(k)).norm();
    if (!(std::abs(dvol) <= o_.max_volume_fraction * area * length)) return false;
    // Feature edges: k's after the collapse (from the original normals of its new ring) are the
    // contracted graph's, (features of r and k) less r and k.
    std::set<std::int32_t> expect;
    for (const std::int32_t w : feature_neighbours(r))
      if (w != k) expect.insert(w);
    for (const std::int32_t w : feature_neighbours(k))
      if (w != r) expect.insert(w);
    std::set<std::int32_t> got;
    std::set<std::int32_t> ring_k = nr;
    ring_k.insert(nk.begin(), nk.end());
    ring_k.erase(r);
    ring_k.erase(k);
    for (const std::int32_t x : ring_k) {
      // The new triangles on edge (k, x): changed ones holding x (and r or k), unchanged ones of k's.
      std::vector<Vec3> normals;
      for (const std::int32_t t : changed) {
        if (t == gone[0] || t == gone[1]) continue;
        const Tri& f = T_[static_cast<std::size_t>(t)];
        if (f[0] != x && f[1] != x && f[2] != x) continue;
        normals.push_back(area_vector(pos0(f[0]), pos0(f[1]), pos0(f[2])));
      }
      if (normals.size() != 2) return false;
      if (cos_between(normals[0], normals[1]) < cos_feature_) got.insert(x);
    }
    if (got != expect) return false;
    plan.q = q_after;
    plan.dvol = dvol;
    return true;
  }

  void apply(const Plan& plan) {
    const std::int32_t r = plan.r, k = plan.k;
    const auto ru = static_cast<std::size_t>(r), ku = static_cast<std::size_t>(k);
    const std::vector<std::int32_t> gone = edge_triangles(r, k);
    // Each removed triangle's data goes to the triangle across its edge from r (which grows over
    // its place): the other triangle on edge (r, opposite).
    for (const std::int32_t g : gone) {
      const std::int32_t o = third(T_[static_cast<std::size_t>(g)], r, k);
      for (const std::int32_t t : edge_triangles(r, o))
        if (t != gone[0] && t != gone[1]) dest_[static_cast<std::size_t>(g)] = t;
    }
    for (const std::int32_t g : gone) {
      alive_t_[static_cast<std::size_t>(g)] = 0;
      for (const std::int32_t w : T_[static_cast<std::size_t>(g)]) {
        auto& l = vt_[static_cast<std::size_t>(w)];
        l.erase(std::remove(l.begin(), l.end(), g), l.end());
      }
    }
    for (const std::int32_t t : vt_[ru]) {
      for (std::int32_t& w : T_[static_cast<std::size_t>(t)])
        if (w == r) w = k;
      vt_[ku].push_back(t);
    }
    std::sort(vt_[ku].begin(), vt_[ku].end());
    vt_[ru].clear();
    alive_v_[ru] = 0;
    // Feature graph: contract (r, k).
    const std::set<std::int32_t> fr = feature_neighbours_stale(r);
    feature_.erase(edge_key(r, k));
    for (const std::int32_t w : fr) {
      if (w == k) continue;
      feature_.erase(edge_key(r, w));
      feature_.insert(edge_key(k, w));
      if (kind_[static_cast<std::size_t>(w)] == VertexKind::ridge)
        for (std::int32_t& n : ridge_nb_[static_cast<std::size_t>(w)])
          if (n == r) n = k;
      if (kind_[ku] == VertexKind::ridge)
        for (std::int32_t& n : ridge_nb_[ku])
          if (n == r) n = w;
    }
    X_[ku] = plan.p;
    X0_[ku] = plan.p0;
    report_.volume_change_m3 += plan.dvol;
  }

  // r's feature neighbours from the feature set alone (its triangles already moved to k).
  std::set<std::int32_t> feature_neighbours_stale(std::int32_t r) const {
    std::set<std::int32_t> n;
    const auto ru = static_cast<std::uint64_t>(r);
    for (const std::uint64_t e : feature_) {
      const std::uint64_t lo = e >> 32, hi = e & 0xffffffffu;
      if (lo == ru) n.insert(static_cast<std::int32_t>(hi));
      if (hi == ru) n.insert(static_cast<std::int32_t>(lo));
    }
    return n;
  }
};

template <class T>
std::vector<T> renumber(const std::vector<T>& old, const std::vector<std::int32_t>& map, std::size_t n_new) {
  if (old.empty()) return {};
  if (old.size() != map.size())
    throw Error("renumber_triangle_sums: " + std::to_string(old.size()) + " values for " + std::to_string(map.size()) +
                " triangles");
  std::vector<T> out(n_new, T{});
  for (std::size_t t = 0; t < old.size(); ++t) {
    const auto to = static_cast<std::size_t>(map[t]);
    if (map[t] < 0 || to >= n_new) throw Error("renumber_triangle_sums: triangle map out of range");
    out[to] += old[t];
  }
  return out;
}

}  // namespace

CollapsedMesh collapse_edges(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V_original,
                             const MeshFeatures& features, const std::vector<std::array<std::int32_t, 2>>& candidates,
                             const EdgeCollapseOptions& options) {
  check_indices(V, F, "collapse_edges");
  check_indices(V_original, F, "collapse_edges");
  if (V.rows() != V_original.rows()) throw Error("collapse_edges: the worn and original meshes differ in vertex count");
  if (features.kind.size() != static_cast<std::size_t>(V.rows()) ||
      features.ridge_neighbours.size() != features.kind.size())
    throw Error("collapse_edges: the features were detected on a different mesh");
  if (!(options.min_area_fraction >= 0.0 && options.min_area_fraction < 1.0) ||
      !(options.min_quality >= 0.0 && options.min_quality < 1.0) ||
      !(options.max_turn_deg >= 0.0 && options.max_turn_deg < 90.0) || !(options.max_volume_fraction >= 0.0))
    throw Error("collapse_edges: an option is out of range");
  Collapser c(V, F, V_original, features, options);
  c.run(candidates);
  return c.finish(V, F);
}

std::vector<double> renumber_triangle_sums(const std::vector<double>& old, const std::vector<std::int32_t>& triangle_map,
                                           std::size_t n_new) {
  return renumber(old, triangle_map, n_new);
}
std::vector<std::int64_t> renumber_triangle_sums(const std::vector<std::int64_t>& old,
                                                 const std::vector<std::int32_t>& triangle_map, std::size_t n_new) {
  return renumber(old, triangle_map, n_new);
}

}  // namespace wearstep
