// Closest point on a triangle by Voronoi regions (Ericson, Real-Time Collision Detection, 5.1.5).
#include "wearstep/geometry/closest_point.hpp"

namespace wearstep {

namespace {

ClosestPoint at(const Vec3& p, const Vec3& q, TriangleFeature feature) {
  return {q, (p - q).squaredNorm(), feature};
}

// Closest point on segment [a, b], reported as the given edge or its end vertices.
ClosestPoint on_segment(const Vec3& p, const Vec3& a, const Vec3& b, TriangleFeature edge,
                        TriangleFeature vertex_a, TriangleFeature vertex_b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? ab.dot(p - a) / len2 : 0.0;
  if (t <= 0.0) return at(p, a, vertex_a);
  if (t >= 1.0) return at(p, b, vertex_b);
  return at(p, a + t * ab, edge);
}

// A triangle with (numerically) no area: the closest point is on one of its sides.
ClosestPoint on_degenerate(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  using TF = TriangleFeature;
  ClosestPoint best = on_segment(p, a, b, TF::edge_ab, TF::vertex_a, TF::vertex_b);
  const ClosestPoint bc = on_segment(p, b, c, TF::edge_bc, TF::vertex_b, TF::vertex_c);
  if (bc.distance2 < best.distance2) best = bc;
  const ClosestPoint ca = on_segment(p, c, a, TF::edge_ca, TF::vertex_c, TF::vertex_a);
  if (ca.distance2 < best.distance2) best = ca;
  return best;
}

}  // namespace

ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Regions are tested from vertices to edges to the face; each test uses only the dot products
  // of the edge vectors with p - a, p - b, p - c, so no square roots or divisions are needed to
  // decide the feature.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return at(p, a, TriangleFeature::vertex_a);

  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return at(p, b, TriangleFeature::vertex_b);

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double t = d1 / (d1 - d3);
    return at(p, a + t * ab, TriangleFeature::edge_ab);
  }

  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return at(p, c, TriangleFeature::vertex_c);

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double t = d2 / (d2 - d6);
    return at(p, a + t * ac, TriangleFeature::edge_ca);
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(p, b + t * (c - b), TriangleFeature::edge_bc);
  }

  // Interior: project onto the plane rather than summing barycentric terms. The result is the
  // same in exact arithmetic, but the projection moves p only along the normal, so the contact
  // normal of a face contact is the face normal to rounding (exactly so on axis-aligned faces).
  const Vec3 n = ab.cross(ac);
  const double nn = n.squaredNorm();
  if (!(nn > 0.0)) return on_degenerate(p, a, b, c);  // rounding let a sliver reach here
  const double s = n.dot(ap) / nn;
  const Vec3 q = p - s * n;
  return {q, s * s * nn, TriangleFeature::face};
}

}  // namespace wearstep
