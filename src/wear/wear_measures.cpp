// The cumulative wear depth of each vertex (closest point on the original surface, found through
// a triangle grid) and the mass balance of one erosion.
#include "wearstep/wear/wear_measures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh_input.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/geometry/closest_point.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/geometry/triangle_grid.hpp"

namespace wearstep {

using wear_detail::check_indices;

namespace {

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

}  // namespace

OriginalSurface::OriginalSurface(const MatrixX3d& V0, const MatrixX3i& F)
    : V0_(V0), F_(F), grid_(build_triangle_grid(V0, F)), seen_(static_cast<std::size_t>(F.rows()), -1) {}

double OriginalSurface::distance_m(const Vec3& p, const Vec3& on_surface) {
  ++query_;
  double best2 = (p - on_surface).squaredNorm();
  if (best2 == 0.0) return 0.0;
  // The answer is within the distance to the given surface point: only the cells overlapping
  // that ball need a look.
  const double radius = std::sqrt(best2);
  const auto c0 = grid_.cell_of(p - Vec3::Constant(radius)), c1 = grid_.cell_of(p + Vec3::Constant(radius));
  for (int k = c0[2]; k <= c1[2]; ++k)
    for (int j = c0[1]; j <= c1[1]; ++j)
      for (int c = c0[0]; c <= c1[0]; ++c) {
        const std::size_t cell = grid_.cell_id(c, j, k);
        for (const std::int32_t *s = grid_.cell_begin(cell), *end = grid_.cell_end(cell); s != end; ++s) {
          const auto f = static_cast<std::size_t>(*s);
          if (seen_[f] == query_) continue;
          seen_[f] = query_;
          const ClosestPoint cp =
              closest_point_on_triangle(p, row(V0_, F_(*s, 0)), row(V0_, F_(*s, 1)), row(V0_, F_(*s, 2)));
          best2 = std::min(best2, cp.distance2);
        }
      }
  return std::sqrt(best2);
}

std::vector<double> vertex_wear_depth(const MatrixX3d& V, const MatrixX3d& V_original, const MatrixX3i& F) {
  check_indices(V_original, F, "vertex_wear_depth");
  if (V.rows() != V_original.rows() || !V.allFinite())
    throw Error("vertex_wear_depth: the worn mesh does not match the original mesh");
  OriginalSurface surface(V_original, F);
  std::vector<double> depth(static_cast<std::size_t>(V.rows()), 0.0);
  // The vertex's own original position lies on the original surface.
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    depth[static_cast<std::size_t>(i)] = surface.distance_m(V.row(i).transpose(), V_original.row(i).transpose());
  return depth;
}

MassBalance mass_balance(const MatrixX3d& V_before, const MatrixX3d& V_after, const MatrixX3i& F,
                         const std::vector<double>& wear_depth_m) {
  check_indices(V_before, F, "mass_balance");
  if (V_after.rows() != V_before.rows() || wear_depth_m.size() != static_cast<std::size_t>(F.rows()))
    throw Error("mass_balance: the meshes or wear depths do not match");
  MassBalance m;
  m.volume_lost_m3 = mesh_volume_m3(V_before, F) - mesh_volume_m3(V_after, F);
  const std::vector<Vec3> before = area_vectors_m2(V_before, F), after = area_vectors_m2(V_after, F);
  for (std::size_t f = 0; f < before.size(); ++f) {
    m.expected_m3 += wear_depth_m[f] * before[f].norm();
    m.expected_midpoint_m3 += wear_depth_m[f] * 0.5 * (before[f].norm() + after[f].norm());
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.ratio = m.expected_m3 != 0.0 ? m.volume_lost_m3 / m.expected_m3 : nan;
  m.ratio_midpoint = m.expected_midpoint_m3 != 0.0 ? m.volume_lost_m3 / m.expected_midpoint_m3 : nan;
  return m;
}

}  // namespace wearstep
