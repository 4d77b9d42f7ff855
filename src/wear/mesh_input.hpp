#pragma once
// The check every public mesh function of src/wear/ makes of its input, and the small pieces the
// local mesh operations (mesh_improve.cpp, mesh_collapse.cpp) share; private to src/wear/.
#include <algorithm>
#include <cstdint>
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/core/types.hpp"

namespace wearstep::wear_detail {

// Throws Error, naming `who`, unless F has triangles, every index names a vertex of V, and
// every vertex position is finite.
inline void check_indices(const MatrixX3d& V, const MatrixX3i& F, const char* who) {
  if (F.rows() == 0) throw Error(std::string(who) + ": the mesh has no triangles");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows())
    throw Error(std::string(who) + ": a triangle refers to a vertex that does not exist");
  if (!V.allFinite()) throw Error(std::string(who) + ": a vertex position is not finite");
}

// One key per undirected edge (a, b).
inline std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

// Half the cross product (q - p) x (r - p): the triangle's area times its unit normal.
inline Vec3 area_vector(const Vec3& p, const Vec3& q, const Vec3& r) { return 0.5 * (q - p).cross(r - p); }

// Cosine of the angle between two vectors (-1 when either is zero, so a collapsed triangle fails
// every "within an angle" test).
inline double cos_between(const Vec3& u, const Vec3& v) {
  const double n = u.norm() * v.norm();
  return n > 0.0 ? u.dot(v) / n : -1.0;
}

}  // namespace wearstep::wear_detail
