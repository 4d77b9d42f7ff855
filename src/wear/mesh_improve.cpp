// Mesh improvement of a worn blade: edge flips of flat quads and relocation of face and ridge
// vertices within the surface, where triangles have become poorly shaped.
#include "wearstep/wear/mesh_improve.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <unordered_map>

#include "mesh_input.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/geometry/mesh_adjacency.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/wear/wear_measures.hpp"

namespace wearstep {

using wear_detail::check_indices;

namespace {

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

// min_triangle_quality's measure of one triangle.
double quality(const Vec3& p, const Vec3& q, const Vec3& r) {
  const double sum2 = (q - p).squaredNorm() + (r - q).squaredNorm() + (p - r).squaredNorm();
  const double area = 0.5 * (q - p).cross(r - p).norm();
  return sum2 > 0.0 ? 4.0 * std::sqrt(3.0) * area / sum2 : 0.0;
}

Vec3 area_vector(const Vec3& p, const Vec3& q, const Vec3& r) { return 0.5 * (q - p).cross(r - p); }

// Cosine of the angle between two vectors (-1 when either is zero, so a collapsed triangle fails
// every "within an angle" test).
double cos_between(const Vec3& u, const Vec3& v) {
  const double n = u.norm() * v.norm();
  return n > 0.0 ? u.dot(v) / n : -1.0;
}

// Union-find over triangle indices, for the groups of flipped triangles.
struct Groups {
  std::vector<std::int32_t> parent;
  std::int32_t find(std::int32_t t) {
    while (parent[static_cast<std::size_t>(t)] != t) {
      parent[static_cast<std::size_t>(t)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(t)])];
      t = parent[static_cast<std::size_t>(t)];
    }
    return t;
  }
  void join(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

void check_options(const MeshImproveOptions& o) {
  if (!(o.quality_threshold > 0.0 && o.quality_threshold < 1.0))
    throw Error("improve_mesh: quality_threshold must be in (0, 1)");
  if (!(o.max_flip_dihedral_deg >= 0.0 && o.max_flip_dihedral_deg < 90.0))
    throw Error("improve_mesh: max_flip_dihedral_deg must be in [0, 90)");
  if (!(o.max_relocation_bend_deg >= 0.0 && o.max_relocation_bend_deg < 90.0))
    throw Error("improve_mesh: max_relocation_bend_deg must be in [0, 90)");
  if (!(o.min_area_fraction >= 0.0 && o.min_area_fraction < 1.0))
    throw Error("improve_mesh: min_area_fraction must be in [0, 1)");
  if (o.max_rounds < 0) throw Error("improve_mesh: max_rounds must not be negative");
  if (!(o.depth_tolerance_rel >= 0.0)) throw Error("improve_mesh: depth_tolerance_rel must not be negative");
}

class Improver {
 public:
  Improver(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V0, const MeshFeatures& features,
           const MeshImproveOptions& o)
      : X_(V), F_(F), X0_(V0), features_(features), o_(o), surface_(V0, F) {
    cos_flip_ = std::cos(o.max_flip_dihedral_deg * pi / 180.0);
    cos_bend_ = std::cos(o.max_relocation_bend_deg * pi / 180.0);
    groups_.parent.resize(static_cast<std::size_t>(F.rows()));
    std::iota(groups_.parent.begin(), groups_.parent.end(), 0);
    moved_.assign(static_cast<std::size_t>(V.rows()), 0);
    depth0_.assign(static_cast<std::size_t>(V.rows()), -1.0);
    const Vec3 lo = V0.colwise().minCoeff().transpose(), hi = V0.colwise().maxCoeff().transpose();
    depth_tol_m_ = o.depth_tolerance_rel * (hi - lo).norm();
    for (const auto& e : features.feature_edges) feature_.push_back(edge_key(e[0], e[1]));
    std::sort(feature_.begin(), feature_.end());
    build_edges();
  }

  ImprovedMesh run() {
    MeshImproveReport& r = report_;
    r.min_quality_before = min_triangle_quality(X_, F_);
    const double volume_before = mesh_volume_m3(X_, F_);
    for (int round = 0; round < o_.max_rounds; ++round) {
      if (!(min_triangle_quality(X_, F_) < o_.quality_threshold)) break;
      ++r.rounds;
      const int changed = (o_.flip ? flip_pass() : 0) + (o_.relocate ? relocation_pass() : 0);
      if (changed == 0) break;
    }
    r.min_quality_after = min_triangle_quality(X_, F_);
    r.volume_change_m3 = mesh_volume_m3(X_, F_) - volume_before;
    for (std::size_t i = 0; i < moved_.size(); ++i) {
      if (!moved_[i]) continue;
      ++r.vertices_moved;
      const auto ii = static_cast<std::int32_t>(i);
      r.max_depth_change_m =
          std::max(r.max_depth_change_m, std::abs(surface_.distance_m(row(X_, ii), row(X0_, ii)) - depth0_[i]));
    }
    // Groups of flipped triangles, by their smallest member (deterministic order).
    std::vector<std::vector<std::int32_t>> by_root(static_cast<std::size_t>(F_.rows()));
    for (std::int32_t t = 0; t < static_cast<std::int32_t>(F_.rows()); ++t)
      if (flipped_.size() > 0 && std::binary_search(flipped_.begin(), flipped_.end(), t))
        by_root[static_cast<std::size_t>(groups_.find(t))].push_back(t);
    for (auto& g : by_root)
      if (!g.empty()) r.flip_groups.push_back(std::move(g));
    return ImprovedMesh{std::move(X_), std::move(F_), std::move(X0_), std::move(report_)};
  }

 private:
  MatrixX3d X_;
  MatrixX3i F_;
  MatrixX3d X0_;
  const MeshFeatures& features_;
  MeshImproveOptions o_;
  OriginalSurface surface_;
  double cos_flip_ = 1.0, cos_bend_ = 1.0, depth_tol_m_ = 0.0;
  std::vector<std::uint64_t> feature_;
  std::unordered_map<std::uint64_t, std::array<std::int32_t, 2>> edges_;  // never iterated: lookups only
  Groups groups_;
  std::vector<std::int32_t> flipped_;  // sorted triangle indices that took part in a flip
  std::vector<std::uint8_t> moved_;
  std::vector<double> depth0_;         // distance to the original surface before the first move
  MeshImproveReport report_;

  Vec3 x(std::int32_t i) const { return row(X_, i); }
  Vec3 x0(std::int32_t i) const { return row(X0_, i); }
  double tri_quality(Eigen::Index t) const { return quality(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))); }

  void build_edges() {
    edges_.clear();
    for (Eigen::Index t = 0; t < F_.rows(); ++t)
      for (int k = 0; k < 3; ++k) {
        auto [it, inserted] = edges_.try_emplace(edge_key(F_(t, k), F_(t, (k + 1) % 3)), std::array<std::int32_t, 2>{-1, -1});
        (it->second[0] < 0 ? it->second[0] : it->second[1]) = static_cast<std::int32_t>(t);
      }
  }
  void replace_edge_triangle(std::int32_t a, std::int32_t b, std::int32_t from, std::int32_t to) {
    auto& e = edges_.at(edge_key(a, b));
    (e[0] == from ? e[0] : e[1]) = to;
  }
  bool is_feature(std::int32_t a, std::int32_t b) const {
    return std::binary_search(feature_.begin(), feature_.end(), edge_key(a, b));
  }

  // The third vertex of triangle t, and whether t runs a -> b.
  std::int32_t third(std::int32_t t, std::int32_t a, std::int32_t b, bool& forward) const {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t u = F_(t, k), v = F_(t, (k + 1) % 3);
      if (u == a && v == b) {
        forward = true;
        return F_(t, (k + 2) % 3);
      }
      if (u == b && v == a) {
        forward = false;
        return F_(t, (k + 2) % 3);
      }
    }
    throw Error("improve_mesh: the edge table is out of date");
  }

  // Candidate edges: the non-feature edges of the triangles below the threshold, ascending.
  std::vector<std::uint64_t> flip_candidates() const {
    std::vector<std::uint64_t> c;
    for (Eigen::Index t = 0; t < F_.rows(); ++t) {
      if (!(tri_quality(t) < o_.quality_threshold)) continue;
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = F_(t, k), b = F_(t, (k + 1) % 3);
        if (!is_feature(a, b)) c.push_back(edge_key(a, b));
      }
    }
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    return c;
  }

  int flip_pass() {
    int flips = 0;
    for (const std::uint64_t key : flip_candidates()) {
      const auto it = edges_.find(key);
      if (it == edges_.end()) continue;  // flipped away earlier in this pass
      const auto a0 = static_cast<std::int32_t>(key >> 32), b0 = static_cast<std::int32_t>(key & 0xffffffffu);
      std::int32_t t0 = it->second[0], t1 = it->second[1];
      if (t0 < 0 || t1 < 0) continue;
      bool forward0 = false, forward1 = false;
      (void)third(t0, a0, b0, forward0);
      if (!forward0) std::swap(t0, t1);  // t0 runs a -> b
      const std::int32_t a = a0, b = b0;
      const std::int32_t c = third(t0, a, b, forward0), d = third(t1, a, b, forward1);
      if (!forward0 || forward1 || c == d) continue;
      if (try_flip(t0, t1, a, b, c, d)) ++flips;
    }
    report_.flips += flips;
    return flips;
  }

  // Triangles t0 = (a, b, c) and t1 = (b, a, d) become (a, d, c) and (d, b, c).
  bool try_flip(std::int32_t t0, std::int32_t t1, std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
    if (edges_.count(edge_key(c, d)) != 0) return false;  // would duplicate an edge
    const Vec3 n0 = area_vector(x(a), x(b), x(c)), n1 = area_vector(x(b), x(a), x(d));
    const Vec3 m0 = area_vector(x(a), x(d), x(c)), m1 = area_vector(x(d), x(b), x(c));
    // The worn quad is flat, and stays so with its new diagonal (a quad that is not convex turns
    // one new triangle over, which fails here too).
    if (!(cos_between(n0, n1) >= cos_flip_ && cos_between(m0, m1) >= cos_flip_ && cos_between(m0, n0) >= cos_flip_ &&
          cos_between(m1, n1) >= cos_flip_ && cos_between(m0, n1) >= cos_flip_ && cos_between(m1, n0) >= cos_flip_))
      return false;
    // On the original surface too: same plane (within the limit), neither new triangle turned.
    const Vec3 o0 = area_vector(x0(a), x0(b), x0(c)), o1 = area_vector(x0(b), x0(a), x0(d));
    const Vec3 p0 = area_vector(x0(a), x0(d), x0(c)), p1 = area_vector(x0(d), x0(b), x0(c));
    if (!(cos_between(o0, o1) >= cos_flip_ && cos_between(p0, o0) >= cos_flip_ && cos_between(p1, o1) >= cos_flip_ &&
          cos_between(p0, o1) >= cos_flip_ && cos_between(p1, o0) >= cos_flip_))
      return false;
    if (!(m0.norm() >= o_.min_area_fraction * p0.norm() && m1.norm() >= o_.min_area_fraction * p1.norm())) return false;
    const double q_old = std::min(quality(x(a), x(b), x(c)), quality(x(b), x(a), x(d)));
    const double q_new = std::min(quality(x(a), x(d), x(c)), quality(x(d), x(b), x(c)));
    if (!(q_new > q_old + 1e-9)) return false;

    F_.row(t0) << a, d, c;
    F_.row(t1) << d, b, c;
    edges_.erase(edge_key(a, b));
    edges_[edge_key(c, d)] = {t0, t1};
    replace_edge_triangle(a, d, t1, t0);
    replace_edge_triangle(b, c, t0, t1);
    groups_.join(t0, t1);
    for (const std::int32_t t : {t0, t1})
      if (!std::binary_search(flipped_.begin(), flipped_.end(), t))
        flipped_.insert(std::upper_bound(flipped_.begin(), flipped_.end(), t), t);
    return true;
  }

  // Relocation sweep over the vertices of the triangles below the threshold, in vertex order.
  int relocation_pass() {
    const VertexTriangles around = build_vertex_triangles(X_.rows(), F_);
    std::vector<std::int32_t> candidates;
    for (Eigen::Index t = 0; t < F_.rows(); ++t)
      if (tri_quality(t) < o_.quality_threshold)
        for (int k = 0; k < 3; ++k) candidates.push_back(F_(t, k));
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    int moves = 0;
    for (const std::int32_t i : candidates) {
      const auto kind = features_.kind[static_cast<std::size_t>(i)];
      if (kind == VertexKind::corner) continue;
      const std::span<const std::int32_t> ring(around.tri.data() + around.start[static_cast<std::size_t>(i)],
                                               around.tri.data() + around.start[static_cast<std::size_t>(i) + 1]);
      if (kind == VertexKind::face ? relocate_face(i, ring) : relocate_ridge(i, ring)) ++moves;
    }
    return moves;
  }

  // Area-weighted centroid of the ring's triangles, and the smallest quality among them.
  Vec3 ring_centroid(std::span<const std::int32_t> ring) const {
    Vec3 sum = Vec3::Zero();
    double area = 0.0;
    for (const std::int32_t t : ring) {
      const Vec3 p = x(F_(t, 0)), q = x(F_(t, 1)), r = x(F_(t, 2));
      const double a = area_vector(p, q, r).norm();
      sum += a * (p + q + r) / 3.0;
      area += a;
    }
    return area > 0.0 ? Vec3(sum / area) : Vec3(Vec3::Zero());
  }
  double ring_quality(std::span<const std::int32_t> ring) const {
    double q = std::numeric_limits<double>::infinity();
    for (const std::int32_t t : ring) q = std::min(q, tri_quality(t));
    return q;
  }

  // Vertex i to worn position p and original position p0, if the ring gets better and nothing
  // turns over, shrinks below the area fraction, or changes the vertex's wear depth.
  bool try_move(std::int32_t i, std::span<const std::int32_t> ring, const Vec3& p, const Vec3& p0) {
    const double q_old = ring_quality(ring);
    std::vector<Vec3> av_old, av0_old;
    for (const std::int32_t t : ring) {
      av_old.push_back(area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))));
      av0_old.push_back(area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2))));
    }
    const Vec3 keep = x(i), keep0 = x0(i);
    if (depth0_[static_cast<std::size_t>(i)] < 0.0) depth0_[static_cast<std::size_t>(i)] = surface_.distance_m(keep, keep0);
    X_.row(i) = p.transpose();
    X0_.row(i) = p0.transpose();
    bool ok = ring_quality(ring) > q_old + 1e-9;
    for (std::size_t k = 0; ok && k < ring.size(); ++k) {
      const std::int32_t t = ring[k];
      const Vec3 av = area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2)));
      const Vec3 av0 = area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2)));
      // Worn: turned by less than 90 degrees, and against the original triangle (erosion's rule).
      // Original: still in its plane, the same way up.
      ok = av.dot(av_old[k]) > 0.0 && av.dot(av0) > 0.0 && cos_between(av0, av0_old[k]) >= 1.0 - 1e-12 &&
           av.norm() >= o_.min_area_fraction * av0.norm();
    }
    ok = ok && std::abs(surface_.distance_m(p, p0) - surface_.distance_m(keep, keep0)) <= depth_tol_m_;
    if (!ok) {
      X_.row(i) = keep.transpose();
      X0_.row(i) = keep0.transpose();
      return false;
    }
    moved_[static_cast<std::size_t>(i)] = 1;
    return true;
  }

  bool relocate_face(std::int32_t i, std::span<const std::int32_t> ring) {
    Vec3 worn = Vec3::Zero(), orig = Vec3::Zero();
    for (const std::int32_t t : ring) {
      worn += area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2)));
      orig += area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2)));
    }
    if (!(worn.norm() > 0.0 && orig.norm() > 0.0)) return false;
    const Vec3 nw = worn.normalized(), n0 = orig.normalized();
    for (const std::int32_t t : ring) {
      // The worn ring is flat within the bend limit; the original ring is one plane.
      if (!(cos_between(area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))), nw) >= cos_bend_)) return false;
      if (!(cos_between(area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2))), n0) >= 1.0 - 1e-12)) return false;
    }
    // The move: normal to the original plane (keeps the distance to it) and to the worn normal
    // (stays in the worn tangent plane): the line nw x n0, or the plane where they agree.
    Vec3 d = ring_centroid(ring) - x(i);
    d -= d.dot(n0) * n0;
    const Vec3 m = nw - nw.dot(n0) * n0;
    if (m.norm() > 1e-12) {
      const Vec3 mh = m.normalized();
      d -= d.dot(mh) * mh;
      d -= d.dot(n0) * n0;
    }
    if (!(d.norm() > 0.0)) return false;
    for (double s = 1.0; s >= 0.125; s *= 0.5)
      if (try_move(i, ring, x(i) + s * d, x0(i) + s * d)) return true;
    return false;
  }

  bool relocate_ridge(std::int32_t i, std::span<const std::int32_t> ring) {
    const auto& nb = features_.ridge_neighbours[static_cast<std::size_t>(i)];
    const Vec3 p = x(i), p0 = x0(i);
    // Both the worn and the original ridge are straight through i.
    const Vec3 ua = x(nb[0]) - p, ub = x(nb[1]) - p;
    if (!(cos_between(-ua, ub) >= cos_bend_)) return false;
    const Vec3 va = x0(nb[0]) - p0, vb = x0(nb[1]) - p0;
    if (!(cos_between(-va, vb) >= 1.0 - 1e-12)) return false;
    const Vec3 d = ring_centroid(ring) - p;
    const double ta = d.dot(ua) / ua.squaredNorm(), tb = d.dot(ub) / ub.squaredNorm();  // fractions of each segment
    const bool to_b = tb >= ta;
    const double t = std::min(to_b ? tb : ta, 0.45);
    if (!(t > 0.0)) return false;
    const Vec3 u = to_b ? ub : ua, v = to_b ? vb : va;
    for (double s = 1.0; s >= 0.125; s *= 0.5)
      if (try_move(i, ring, p + s * t * u, p0 + s * t * v)) return true;
    return false;
  }
};

}  // namespace

ImprovedMesh improve_mesh(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V_original,
                          const MeshFeatures& features, const MeshImproveOptions& options) {
  check_indices(V, F, "improve_mesh");
  check_indices(V_original, F, "improve_mesh");
  check_options(options);
  if (V.rows() != V_original.rows()) throw Error("improve_mesh: the worn and original meshes differ in vertex count");
  if (features.kind.size() != static_cast<std::size_t>(V.rows()) ||
      features.ridge_neighbours.size() != features.kind.size())
    throw Error("improve_mesh: the features were detected on a different mesh");
  return Improver(V, F, V_original, features, options).run();
}

}  // namespace wearstep
