#pragma once
// What erosion did to the blade: the cumulative wear depth of each vertex against the original
// surface, and the mass balance of one erosion (volume lost against the wear prescribed).
#include <cstdint>
#include <vector>

#include "wearstep/core/types.hpp"
#include "wearstep/geometry/triangle_grid.hpp"

namespace wearstep {

// Distance from points to the surface of a mesh (the original blade), through a triangle grid
// built once: what vertex_wear_depth measures per vertex, and what mesh improvement
// (wear/mesh_improve.hpp) checks it keeps. Not thread-safe (it marks the triangles it visited).
class OriginalSurface {
 public:
  OriginalSurface(const MatrixX3d& V0, const MatrixX3i& F);
  // `on_surface`: a point of the surface (a vertex's original position), which bounds the search
  // to the ball through it.
  double distance_m(const Vec3& p, const Vec3& on_surface);

 private:
  MatrixX3d V0_;
  MatrixX3i F_;
  TriangleGrid grid_;
  std::vector<std::int64_t> seen_;
  std::int64_t query_ = 0;
};

// Per vertex (#V), the distance from V's vertex to the surface of the original mesh
// (V_original, F): the cumulative wear depth. V and V_original share F, vertex for vertex.
std::vector<double> vertex_wear_depth(const MatrixX3d& V, const MatrixX3d& V_original, const MatrixX3i& F);

struct MassBalance {
  double volume_lost_m3 = 0.0;        // mesh_volume(before) - mesh_volume(after)
  double expected_m3 = 0.0;           // sum_E W_E A_E(before), the paper's definition
  double ratio = 0.0;                 // volume_lost / expected (NaN when expected is 0)
  // sum_E W_E (A_E(before) + A_E(after)) / 2: faces shrink as a convex blade wears, so this
  // trapezoidal estimate is second-order accurate where the paper's is first-order.
  double expected_midpoint_m3 = 0.0;
  double ratio_midpoint = 0.0;
};

MassBalance mass_balance(const MatrixX3d& V_before, const MatrixX3d& V_after, const MatrixX3i& F,
                         const std::vector<double>& wear_depth_m);

}  // namespace wearstep
