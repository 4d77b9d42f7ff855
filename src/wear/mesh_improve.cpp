// Mesh improvement of a worn blade: edge flips of flat quads and relocation of face and ridge
// vertices on the eroded surface, where triangles have become poorly shaped.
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
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_adjacency.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/wear/wear_measures.hpp"

namespace wearstep {

using wear_detail::area_vector;
using wear_detail::check_indices;
using wear_detail::cos_between;
using wear_detail::edge_key;

namespace {

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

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
}

class Improver {
 public:
  Improver(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& V0, const MeshFeatures& features,
           const MeshImproveOptions& o)
      : X_(V), F_(F), X0_(V0), Xin_(V), Fin_(F), X0in_(V0), around_in_(build_vertex_triangles(V.rows(), F)),
        features_(features), o_(o), surface_(V0, F) {
    cos_flip_ = std::cos(o.max_flip_dihedral_deg * pi / 180.0);
    cos_bend_ = std::cos(o.max_relocation_bend_deg * pi / 180.0);
    groups_.parent.resize(static_cast<std::size_t>(F.rows()));
    std::iota(groups_.parent.begin(), groups_.parent.end(), 0);
    moved_.assign(static_cast<std::size_t>(V.rows()), 0);
    depth0_.assign(static_cast<std::size_t>(V.rows()), -1.0);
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
  // The input (eroded) mesh: relocated vertices are put on its worn surface, their original
  // positions interpolated on its original one.
  const MatrixX3d Xin_;
  const MatrixX3i Fin_;
  const MatrixX3d X0in_;
  VertexTriangles around_in_;
  const MeshFeatures& features_;
  MeshImproveOptions o_;
  OriginalSurface surface_;
  double cos_flip_ = 1.0, cos_bend_ = 1.0;
  std::vector<std::uint64_t> feature_;
  std::unordered_map<std::uint64_t, std::array<std::int32_t, 2>> edges_;  // never iterated: lookups only
  Groups groups_;
  std::vector<std::int32_t> flipped_;  // sorted triangle indices that took part in a flip
  std::vector<std::uint8_t> moved_;
  std::vector<double> depth0_;         // distance to the original surface before the first move
  MeshImproveReport report_;

  Vec3 x(std::int32_t i) const { return row(X_, i); }
  Vec3 x0(std::int32_t i) const { return row(X0_, i); }
  double tri_quality(Eigen::Index t) const { return triangle_quality(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))); }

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
    const double q_old = std::min(triangle_quality(x(a), x(b), x(c)), triangle_quality(x(b), x(a), x(d)));
    const double q_new = std::min(triangle_quality(x(a), x(d), x(c)), triangle_quality(x(d), x(b), x(c)));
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
  // Mean of the ring's other vertices (the umbrella operator's target).
  Vec3 link_mean(std::int32_t i, std::span<const std::int32_t> ring) const {
    Vec3 sum = Vec3::Zero();
    int n = 0;
    for (const std::int32_t t : ring)
      for (int k = 0; k < 3; ++k)
        if (F_(t, k) != i) {
          sum += x(F_(t, k));
          ++n;
        }
    return n > 0 ? Vec3(sum / n) : x(i);  // each link vertex counted twice: the mean is the same
  }
  // Mean length of the ring's edges at vertex i: the scale of its pattern search.
  double mean_link_edge(std::int32_t i, std::span<const std::int32_t> ring) const {
    double sum = 0.0;
    int n = 0;
    for (const std::int32_t t : ring)
      for (int k = 0; k < 3; ++k)
        if (F_(t, k) != i) {
          sum += (x(F_(t, k)) - x(i)).norm();
          ++n;
        }
    return n > 0 ? sum / n : 0.0;
  }
  double ring_quality(std::span<const std::int32_t> ring) const {
    double q = std::numeric_limits<double>::infinity();
    for (const std::int32_t t : ring) q = std::min(q, tri_quality(t));
    return q;
  }

  // The smallest quality of the ring with vertex i at worn position p and original position p0,
  // or -1 where a ring triangle would turn over (against itself before the move or against its
  // original triangle: erosion's rule), leave its original plane, or shrink below the area
  // fraction. The mesh is left as it was.
  double moved_ring_quality(std::int32_t i, std::span<const std::int32_t> ring, const Vec3& p, const Vec3& p0) {
    std::vector<Vec3> av_old, av0_old;
    for (const std::int32_t t : ring) {
      av_old.push_back(area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))));
      av0_old.push_back(area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2))));
    }
    const Vec3 keep = x(i), keep0 = x0(i);
    X_.row(i) = p.transpose();
    X0_.row(i) = p0.transpose();
    bool ok = true;
    for (std::size_t k = 0; ok && k < ring.size(); ++k) {
      const std::int32_t t = ring[k];
      const Vec3 av = area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2)));
      const Vec3 av0 = area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2)));
      // Worn: turned by less than 90 degrees, and against the original triangle (erosion's rule).
      // Original: still in its plane, the same way up.
      ok = av.dot(av_old[k]) > 0.0 && av.dot(av0) > 0.0 && cos_between(av0, av0_old[k]) >= 1.0 - 1e-12 &&
           av.norm() >= o_.min_area_fraction * av0.norm();
    }
    const double q = ok ? ring_quality(ring) : -1.0;
    X_.row(i) = keep.transpose();
    X0_.row(i) = keep0.transpose();
    return q;
  }

  // Of the candidate positions (worn, original), the one that raises the ring's smallest quality
  // most, if any raises it: vertex i goes there.
  bool move_to_best(std::int32_t i, std::span<const std::int32_t> ring, const std::vector<std::pair<Vec3, Vec3>>& to) {
    const double q_old = ring_quality(ring);
    double best = q_old + 1e-9;
    const std::pair<Vec3, Vec3>* pick = nullptr;
    for (const auto& c : to) {
      const double q = moved_ring_quality(i, ring, c.first, c.second);
      if (q > best) {
        best = q;
        pick = &c;
      }
    }
    if (pick == nullptr) return false;
    if (depth0_[static_cast<std::size_t>(i)] < 0.0) depth0_[static_cast<std::size_t>(i)] = surface_.distance_m(x(i), x0(i));
    X_.row(i) = pick->first.transpose();
    X0_.row(i) = pick->second.transpose();
    moved_[static_cast<std::size_t>(i)] = 1;
    return true;
  }

  // The point of the input worn surface nearest q among the input triangles of the vertex's
  // original face (unit normal n0) around the vertices of its ring, and the same barycentric
  // combination of that triangle's original positions. False if there is none.
  bool project_on_input_face(std::span<const std::int32_t> ring, const Vec3& n0, const Vec3& q, Vec3& p, Vec3& p0) const {
    std::vector<std::int32_t> near;
    for (const std::int32_t t : ring)
      for (int k = 0; k < 3; ++k) {
        const auto v = static_cast<std::size_t>(F_(t, k));
        near.insert(near.end(), around_in_.tri.begin() + around_in_.start[v], around_in_.tri.begin() + around_in_.start[v + 1]);
      }
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    double best = std::numeric_limits<double>::infinity();
    for (const std::int32_t t : near) {
      const Vec3 a0 = row(X0in_, Fin_(t, 0)), b0 = row(X0in_, Fin_(t, 1)), c0 = row(X0in_, Fin_(t, 2));
      if (!(cos_between(area_vector(a0, b0, c0), n0) >= 1.0 - 1e-12)) continue;  // another face
      const Vec3 a = row(Xin_, Fin_(t, 0)), b = row(Xin_, Fin_(t, 1)), c = row(Xin_, Fin_(t, 2));
      const ClosestPoint cp = closest_point_on_triangle(q, a, b, c);
      if (!(cp.distance2 < best)) continue;
      best = cp.distance2;
      const Vec3 w = barycentric(cp.point, a, b, c);
      p = w[0] * a + w[1] * b + w[2] * c;
      p0 = w[0] * a0 + w[1] * b0 + w[2] * c0;
    }
    return best < std::numeric_limits<double>::infinity();
  }

  // Barycentric coordinates of a point of triangle (a, b, c), clamped to the triangle.
  static Vec3 barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 e0 = b - a, e1 = c - a, d = p - a;
    const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = d.dot(e0), d21 = d.dot(e1);
    const double den = d00 * d11 - d01 * d01;
    Vec3 w(1.0, 0.0, 0.0);
    if (den > 0.0) {
      w[1] = (d11 * d20 - d01 * d21) / den;
      w[2] = (d00 * d21 - d01 * d20) / den;
      w[1] = std::clamp(w[1], 0.0, 1.0);
      w[2] = std::clamp(w[2], 0.0, 1.0 - w[1]);
      w[0] = 1.0 - w[1] - w[2];
    }
    return w;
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
      // The worn ring is a graph over its tangent plane (within the bend limit); the original
      // ring is one plane, so original positions interpolated in it stay on the original face.
      if (!(cos_between(area_vector(x(F_(t, 0)), x(F_(t, 1)), x(F_(t, 2))), nw) >= cos_bend_)) return false;
      if (!(cos_between(area_vector(x0(F_(t, 0)), x0(F_(t, 1)), x0(F_(t, 2))), n0) >= 1.0 - 1e-12)) return false;
    }
    // Trial points in the tangent plane: toward the ring's centroid and its link's mean (the
    // usual smoothing targets), and a compass of eight directions at three step lengths (a
    // pattern search, for slivers that no centroid mends), each taken to the input worn surface.
    std::vector<Vec3> trial;
    for (const Vec3& target : {ring_centroid(ring), link_mean(i, ring)}) {
      Vec3 d = target - x(i);
      d -= d.dot(nw) * nw;
      if (d.norm() > 0.0)
        for (double s = 1.0; s >= 0.125; s *= 0.5) trial.push_back(x(i) + s * d);
    }
    const Vec3 u = nw.unitOrthogonal(), v = nw.cross(u);
    const double h = mean_link_edge(i, ring);
    for (const double step : {0.3, 0.1, 0.03})
      for (int k = 0; k < 8; ++k) {
        const double angle = k * pi / 4.0;
        trial.push_back(x(i) + step * h * (std::cos(angle) * u + std::sin(angle) * v));
      }
    std::vector<std::pair<Vec3, Vec3>> to;
    for (const Vec3& q : trial) {
      Vec3 p, p0;
      if (project_on_input_face(ring, n0, q, p, p0)) to.emplace_back(p, p0);
    }
    return move_to_best(i, ring, to);
  }

  bool relocate_ridge(std::int32_t i, std::span<const std::int32_t> ring) {
    const auto& nb = features_.ridge_neighbours[static_cast<std::size_t>(i)];
    // The original ridge is straight through i (so positions along it stay on it), and the input
    // worn ridge bends there by no more than the bend limit.
    const Vec3 va = x0(nb[0]) - x0(i), vb = x0(nb[1]) - x0(i);
    if (!(cos_between(-va, vb) >= 1.0 - 1e-12)) return false;
    const Vec3 pi_in = row(Xin_, i), pa = row(Xin_, nb[0]), pb = row(Xin_, nb[1]);
    const Vec3 p0i = row(X0in_, i), p0a = row(X0in_, nb[0]), p0b = row(X0in_, nb[1]);
    if (!(cos_between(pi_in - pa, pb - pi_in) >= cos_bend_)) return false;
    // Positions on the input polyline a - i - b by signed arc length s from i (negative toward a).
    const double la = (pa - pi_in).norm(), lb = (pb - pi_in).norm();
    if (!(la > 0.0 && lb > 0.0)) return false;
    const auto at = [&](double s) {
      return s < 0.0 ? std::pair<Vec3, Vec3>(pi_in + (-s / la) * (pa - pi_in), p0i + (-s / la) * (p0a - p0i))
                     : std::pair<Vec3, Vec3>(pi_in + (s / lb) * (pb - pi_in), p0i + (s / lb) * (p0b - p0i));
    };
    // The current position's arc length (it is on the polyline: it never left it).
    const Vec3 p = x(i);
    const double s_now = (p - pi_in).dot(pb - pi_in) > 0.0 ? (p - pi_in).norm() : -(p - pi_in).norm();
    // The ring centroid's arc length: its projection on the segment the move points along.
    const Vec3 d = ring_centroid(ring) - p;
    const Vec3 ua = (pa - pi_in) / la, ub = (pb - pi_in) / lb;
    const double s_target = d.dot(ub) >= d.dot(ua) ? s_now + d.dot(ub) : s_now - d.dot(ua);
    // Toward the centroid, and a pattern search both ways along the ridge.
    std::vector<double> trial;
    for (double f = 1.0; f >= 0.125; f *= 0.5) trial.push_back(s_now + f * (s_target - s_now));
    for (const double step : {0.3, 0.1, 0.03})
      for (const double sign : {-1.0, 1.0}) trial.push_back(s_now + sign * step * 0.5 * (la + lb));
    std::vector<std::pair<Vec3, Vec3>> to;
    for (const double t : trial) {
      const double s = std::clamp(t, -0.9 * la, 0.9 * lb);
      if (s != s_now) to.push_back(at(s));
    }
    return move_to_best(i, ring, to);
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
