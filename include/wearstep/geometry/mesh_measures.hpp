#pragma once
// Measures of a triangle mesh given as V/F (core/types.hpp): enclosed volume, triangle areas,
// area vectors and centroids, the shape quality of its triangles, the smallest altitude around
// each vertex, and its thinnest part.
#include <cmath>
#include <vector>

#include "wearstep/core/types.hpp"
#include "wearstep/geometry/mesh_adjacency.hpp"

namespace wearstep {

// Signed volume of a closed mesh (divergence theorem); positive for an outward-oriented one.
// Summed over tetrahedra from reference_m instead of the origin: the same sum for a closed
// mesh, but without the cancellation of far-away coordinates when reference_m lies near the
// mesh.
double mesh_volume_m3(const MatrixX3d& V, const MatrixX3i& F, const Vec3& reference_m);
// The same from the first vertex (0 for a mesh without vertices).
double mesh_volume_m3(const MatrixX3d& V, const MatrixX3i& F);

// Area of triangle f; throws Error if f is not a triangle of F.
double triangle_area_m2(const MatrixX3d& V, const MatrixX3i& F, int f);

// Per triangle (#F), half the cross product (b - a) x (c - a): its area times its unit normal
// (outward on an outward-oriented mesh). Indices are not checked.
std::vector<Vec3> area_vectors_m2(const MatrixX3d& V, const MatrixX3i& F);

// Centroid of triangle f (not checked).
Vec3 triangle_centroid_m(const MatrixX3d& V, const MatrixX3i& F, Eigen::Index f);

// Shape quality 4 sqrt(3) A / (l0^2 + l1^2 + l2^2) of the triangle (p, q, r): 1 equilateral, 0
// degenerate, sqrt(3)/2 for the right isosceles triangles of build_blade_mesh.
inline double triangle_quality(const Vec3& p, const Vec3& q, const Vec3& r) {
  const double sum2 = (q - p).squaredNorm() + (r - q).squaredNorm() + (p - r).squaredNorm();
  const double area = 0.5 * (q - p).cross(r - p).norm();
  return sum2 > 0.0 ? 4.0 * std::sqrt(3.0) * area / sum2 : 0.0;
}

// Smallest triangle_quality over the triangles.
double min_triangle_quality(const MatrixX3d& V, const MatrixX3i& F);

// Per vertex, the smallest altitude (2 area / longest edge) of the triangles around it: the
// scale on which moving the vertex can flip one. around: build_vertex_triangles of F;
// area_vectors: area_vectors_m2 of V and F. Infinite for a vertex of no triangle.
std::vector<double> vertex_min_altitude_m(const MatrixX3d& V, const MatrixX3i& F, const VertexTriangles& around,
                                          const std::vector<Vec3>& area_vectors);

// The thinnest part of a closed mesh: from each vertex along its inward direction (minus the
// area-weighted normal), the distance to the first triangle not incident to it; the smallest
// such distance and its vertex. Infinite when no ray hits (an open or degenerate mesh).
struct MeshThickness {
  double thickness_m = 0.0;
  Vec3 at_m = Vec3::Zero();
};
MeshThickness min_mesh_thickness(const MatrixX3d& V, const MatrixX3i& F);

}  // namespace wearstep
