// A super-quadric against a closed triangle mesh: per-mesh flat features, the triangle search on
// each candidate, and the rule that keeps one contact per genuine mesh feature.
#include "wearstep/contact/superquadric_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "superquadric_search.hpp"
#include "wearstep/core/error.hpp"

namespace wearstep {

using namespace sq_detail;

namespace {

const double cos_merge_angle = std::cos(25.0 * pi / 180.0);  // contacts closer in normal are one

Vec3 row(const MatrixX3d& V, int i) { return V.row(i).transpose(); }

Vec3 triangle_normal(const MatrixX3d& V, const MatrixX3i& F, int t) {
  const Vec3 a = row(V, F(t, 0));
  return (row(V, F(t, 1)) - a).cross(row(V, F(t, 2)) - a).normalized();
}

// Every triangle around vertex vi has the same normal (the vertex lies inside a flat region).
// adj.normal must be filled.
bool vertex_is_flat(const MeshAdjacency& adj, int vi, const Vec3& N) {
  for (int e = adj.around.start[vi]; e < adj.around.start[vi + 1]; ++e)
    if (adj.normal[static_cast<std::size_t>(adj.around.tri[e])].dot(N) < 1.0 - 1e-12) return false;
  return true;
}

// The other triangle on edge (va, vb) has the same normal. adj.normal must be filled.
bool edge_is_flat(const MatrixX3i& F, const MeshAdjacency& adj, int t, int va, int vb, const Vec3& N) {
  for (int e = adj.around.start[va]; e < adj.around.start[va + 1]; ++e) {
    const int s = adj.around.tri[e];
    if (s == t) continue;
    if (F(s, 0) != vb && F(s, 1) != vb && F(s, 2) != vb) continue;
    return adj.normal[static_cast<std::size_t>(s)].dot(N) >= 1.0 - 1e-12;
  }
  return false;  // a boundary edge: keep it
}

}  // namespace

MeshAdjacency build_mesh_adjacency(const MatrixX3d& V, const MatrixX3i& F) {
  MeshAdjacency adj;
  adj.around = build_vertex_triangles(V.rows(), F);  // throws on a vertex index out of range
  adj.normal.resize(static_cast<std::size_t>(F.rows()));
  for (int t = 0; t < F.rows(); ++t) adj.normal[static_cast<std::size_t>(t)] = triangle_normal(V, F, t);
  adj.flat.assign(static_cast<std::size_t>(F.rows()), 0);
  adj.edge_cone_rad.assign(3 * static_cast<std::size_t>(F.rows()), pi);
  for (int t = 0; t < F.rows(); ++t) {
    const Vec3& N = adj.normal[static_cast<std::size_t>(t)];
    for (int k = 0; k < 3; ++k) {
      const int va = F(t, k), vb = F(t, (k + 1) % 3);
      const Vec3 p0 = row(V, va), p1 = row(V, vb), opp = row(V, F(t, (k + 2) % 3));
      const Vec3 u = edge_outward(p0, p1, opp, N);
      for (int e = adj.around.start[va]; e < adj.around.start[va + 1]; ++e) {
        const int s = adj.around.tri[e];
        if (s == t || (F(s, 0) != vb && F(s, 1) != vb && F(s, 2) != vb)) continue;
        const Vec3& N2 = adj.normal[static_cast<std::size_t>(s)];
        adj.edge_cone_rad[3 * static_cast<std::size_t>(t) + static_cast<std::size_t>(k)] =
            std::atan2(N2.dot(u), N2.dot(N));
        break;
      }
    }
  }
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

// No vertex of a triangle around vertex vi lies further along n than vi itself, beyond a slope
// of 1e-3 (0.06 degrees): n . (w - v) <= 1e-3 |w - v|. A worn mesh is wavy (after mini-sq's
// first window a ridge's vertices lie 0.1-0.4 um off a line, slopes of 3e-4 over 0.5 mm edges)
// and its contacts must not vanish for that; a slope below 1e-3 costs at most 1e-3 of the part of
// the neighbour's edge inside the particle (2 um across a whole mini-sq particle, far less in
// practice, and the neighbour's own feature, if deeper, is kept by the merge). The fake edge
// between coplanar triangles this rule was made for is not searched at all now: its normal
// cone is empty (FeatureMask::edge_cone_rad).
bool extreme_at(const MatrixX3d& V, const MatrixX3i& F, const MeshAdjacency& adj, int vi, const Vec3& n) {
  const Vec3 p = row(V, vi);
  for (int e = adj.around.start[vi]; e < adj.around.start[vi + 1]; ++e) {
    const int s = adj.around.tri[e];
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = row(V, F(s, k)) - p;
      if (n.dot(d) > 1e-3 * d.norm()) return false;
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

// A vertex is genuine at n if it is extreme along n for the mesh around it (FeatureMask::genuine:
// n lies in the vertex's normal cone). An edge is genuine at every normal the triangle search
// gives it: those lie in its normal cone (MeshAdjacency::edge_cone_rad), between the normals of
// its two triangles, and its support point lies on it (0 <= t <= 1), as a sphere's closest point
// on an edge is genuine when the triangle across it is not closer (BladeGrid::find). Its
// vertices need not be extreme: on a ridge that is worn deeper in one place than on either side
// (concave along its length, convex across it), every ridge vertex is a saddle, extreme along no
// normal, and requiring it would drop every contact with the ridge (docs/superquadric.md).
struct GenuineContext {
  const MatrixX3d* V;
  const MatrixX3i* F;
  const MeshAdjacency* adj;
  int vi[3];
};
bool feature_is_genuine(const void* context, TriangleFeature feature, const Vec3& n) {
  const auto& g = *static_cast<const GenuineContext*>(context);
  const int fk = static_cast<int>(feature);
  if (fk >= static_cast<int>(TriangleFeature::vertex_a))
    return extreme_at(*g.V, *g.F, *g.adj, g.vi[fk - static_cast<int>(TriangleFeature::vertex_a)], n);
  return true;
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
                               const ShapeContactOptions& o, ContactCounters* counters, const ShapeFactors* factors) {
  if (adj.normal.size() != static_cast<std::size_t>(F.rows()) || adj.flat.size() != adj.normal.size() ||
      adj.edge_cone_rad.size() != 3 * adj.normal.size())
    throw Error("super-quadric mesh contact: the mesh adjacency was built for another mesh");
  const ShapeFactors own = factors ? ShapeFactors{} : superquadric_factors(A);
  const ShapeFactors& shape_factors = factors ? *factors : own;
  const double r_bound = shape_factors.bounding_radius_m;
  const Mat3 R = q.normalized().toRotationMatrix();
  TriangleShortcuts shortcuts;
  shortcuts.bound = shape_factors.bound;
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
      mask.edge_cone_rad[k] = adj.edge_cone_rad[3 * static_cast<std::size_t>(t) + static_cast<std::size_t>(k)];
    }
    // The triangle reports the least overlap among its genuine features only.
    const GenuineContext genuine{&V, &F, &adj, {vi[0], vi[1], vi[2]}};
    mask.genuine = feature_is_genuine;
    mask.context = &genuine;
    TriangleFeature feature;
    const ShapeContact sc = triangle_contact(A, x, R, r_bound, a, b, c, o, mask, feature, &shortcuts);
    if (counters) count_contact(*counters, sc);
    if (!sc.touching) continue;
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
    // A particle over a shallow crease of a worn, wavy surface touches it at several features
    // whose normals differ by a fraction of a degree: one contact, the deepest, as for spheres
    // (BladeGrid::find, 25 degrees), or it would feel the surface two or three times over.
    for (int j = 0; j < n_out && !merged; ++j) {
      if (!(out[j].contact.normal.dot(sc.normal) > cos_merge_angle)) continue;
      merged = true;
      if (sc.overlap_m > out[j].contact.overlap_m) out[j] = cand;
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
