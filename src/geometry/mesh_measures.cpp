#include "wearstep/geometry/mesh_measures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/geometry/ray_cast.hpp"
#include "wearstep/geometry/triangle_grid.hpp"

namespace wearstep {

namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

}  // namespace

double mesh_volume_m3(const MatrixX3d& V, const MatrixX3i& F, const Vec3& reference_m) {
  double six_volume = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)).transpose() - reference_m;
    const Vec3 b = V.row(F(f, 1)).transpose() - reference_m;
    const Vec3 c = V.row(F(f, 2)).transpose() - reference_m;
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

double mesh_volume_m3(const MatrixX3d& V, const MatrixX3i& F) {
  if (V.rows() == 0) return 0.0;
  return mesh_volume_m3(V, F, V.row(0).transpose());
}

double triangle_area_m2(const MatrixX3d& V, const MatrixX3i& F, int f) {
  if (f < 0 || f >= F.rows()) throw Error("triangle_area_m2: triangle index " + std::to_string(f) + " out of range");
  const Vec3 a = V.row(F(f, 0)).transpose();
  const Vec3 b = V.row(F(f, 1)).transpose();
  const Vec3 c = V.row(F(f, 2)).transpose();
  return 0.5 * (b - a).cross(c - a).norm();
}

std::vector<Vec3> area_vectors_m2(const MatrixX3d& X, const MatrixX3i& F) {
  std::vector<Vec3> a(static_cast<std::size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 p = row(X, F(f, 0)), q = row(X, F(f, 1)), r = row(X, F(f, 2));
    a[static_cast<std::size_t>(f)] = 0.5 * (q - p).cross(r - p);
  }
  return a;
}

Vec3 triangle_centroid_m(const MatrixX3d& X, const MatrixX3i& F, Eigen::Index f) {
  return (row(X, F(f, 0)) + row(X, F(f, 1)) + row(X, F(f, 2))) / 3.0;
}

double min_triangle_quality(const MatrixX3d& V, const MatrixX3i& F) {
  double q_min = F.rows() > 0 ? infinity : 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    q_min = std::min(q_min, triangle_quality(row(V, F(f, 0)), row(V, F(f, 1)), row(V, F(f, 2))));
  }
  return q_min;
}

std::vector<double> vertex_min_altitude_m(const MatrixX3d& X, const MatrixX3i& F, const VertexTriangles& around,
                                          const std::vector<Vec3>& av) {
  std::vector<double> tri_h(static_cast<std::size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 p = row(X, F(f, 0)), q = row(X, F(f, 1)), r = row(X, F(f, 2));
    const double longest = std::sqrt(std::max({(q - p).squaredNorm(), (r - q).squaredNorm(), (p - r).squaredNorm()}));
    tri_h[static_cast<std::size_t>(f)] = longest > 0.0 ? 2.0 * av[static_cast<std::size_t>(f)].norm() / longest : 0.0;
  }
  std::vector<double> h(around.start.size() - 1, infinity);
  for (std::size_t i = 0; i + 1 < around.start.size(); ++i)
    for (auto t = around.start[i]; t < around.start[i + 1]; ++t)
      h[i] = std::min(h[i], tri_h[static_cast<std::size_t>(around.tri[static_cast<std::size_t>(t)])]);
  return h;
}

MeshThickness min_mesh_thickness(const MatrixX3d& X, const MatrixX3i& F) {
  MeshThickness out;
  out.thickness_m = infinity;
  if (X.rows() == 0 || F.rows() == 0) return out;
  // Area-weighted vertex normals (their length does not matter: only the direction is used).
  const std::vector<Vec3> av = area_vectors_m2(X, F);
  MatrixX3d normal = MatrixX3d::Zero(X.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) normal.row(F(f, k)) += av[static_cast<std::size_t>(f)].transpose();
  const TriangleGrid grid = build_triangle_grid(X, F);
  const double t_min = 1e-6 * grid.cell_m();
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const Vec3 n = normal.row(i).transpose();
    if (!(n.norm() > 0.0)) continue;
    const Vec3 o = row(X, static_cast<std::int32_t>(i));
    const RayHit hit = cast_ray(grid, X, F, o, -n / n.norm(), static_cast<std::int32_t>(i), t_min);
    if (hit.tri >= 0 && hit.t < out.thickness_m) {
      out.thickness_m = hit.t;
      out.at_m = o;
    }
  }
  return out;
}

}  // namespace wearstep
