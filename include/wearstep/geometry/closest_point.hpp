#pragma once
// Closest point on a triangle to a point, with the feature it lies on.
#include <cstdint>

#include "wearstep/core/types.hpp"

namespace wearstep {

// Which feature of triangle (a, b, c) holds the closest point.
enum class TriangleFeature : std::int8_t { face = 0, edge_ab, edge_bc, edge_ca, vertex_a, vertex_b, vertex_c };

struct ClosestPoint {
  Vec3 point;
  double distance2 = 0.0;   // squared distance from the query point
  TriangleFeature feature = TriangleFeature::face;
};

// Exact region-based closest point (Ericson, Real-Time Collision Detection, 5.1.5).
ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace wearstep
