// Face-offsetting erosion of a closed triangle mesh (Jiao 2007, J. Comput. Phys. 220; paper eq 7):
// the displacement of each sub-step, the worn-through check before anything moves, the halving
// of sub-steps that would flip or collapse a triangle, and tangential smoothing.
#include "wearstep/wear/erosion.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "mesh_input.hpp"
#include "wearstep/core/format.hpp"
#include "wearstep/geometry/mesh_adjacency.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/geometry/ray_cast.hpp"
#include "wearstep/geometry/triangle_grid.hpp"

namespace wearstep {

using wear_detail::check_indices;

namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();

Vec3 row(const MatrixX3d& X, std::int32_t i) { return X.row(i).transpose(); }

// Vertex -> incident triangles and vertex -> 1-ring neighbours (geometry/mesh_adjacency.hpp).
struct Incidence {
  VertexTriangles triangles;
  VertexNeighbours neighbours;
};

Incidence build_incidence(Eigen::Index n_v, const MatrixX3i& F) {
  Incidence inc;
  inc.triangles = build_vertex_triangles(n_v, F);
  inc.neighbours = build_vertex_neighbours(inc.triangles, F);
  return inc;
}

// First triangle that flips (area vector turns by 90 degrees or more against the previous
// state, or against the original blade, so that a turn spread over several sub-steps or windows
// is caught too) or collapses (area below the fraction of its original); tri = -1 if none.
struct BadTriangle {
  std::int32_t tri = -1;
  bool flipped = false;
};

BadTriangle first_bad_triangle(const std::vector<Vec3>& av_old, const std::vector<Vec3>& av_new,
                               const MeshFeatures& features, double min_fraction) {
  const std::vector<double>& area0 = features.original_area_m2;
  for (std::size_t f = 0; f < av_new.size(); ++f) {
    const bool flipped = !(av_new[f].dot(av_old[f]) > 0.0) || !(av_new[f].dot(features.original_normal[f]) > 0.0);
    if (flipped || !(av_new[f].norm() >= min_fraction * area0[f])) return {static_cast<std::int32_t>(f), flipped};
  }
  return {};
}

// Displacement U of every vertex for offsetting triangle E inward by scale * depth[E]: the
// least-squares intersection of the offset planes restricted to the kept eigen-directions of
// A = sum_E A_E n_E n_E^T (see erode in the header). Vertices whose triangles are all unworn
// get exactly zero, so wear stays local.
void offset_displacement(const MeshFeatures& features, const Incidence& inc, const std::vector<Vec3>& av,
                         const std::vector<double>& depth_m, double scale, double eigenvalue_floor, MatrixX3d& U) {
  const std::size_t nv = inc.triangles.start.size() - 1;
  U.setZero(static_cast<Eigen::Index>(nv), 3);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  for (std::size_t i = 0; i < nv; ++i) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3 b = Vec3::Zero();
    bool worn = false;
    for (auto t = inc.triangles.start[i]; t < inc.triangles.start[i + 1]; ++t) {
      const auto f = static_cast<std::size_t>(inc.triangles.tri[static_cast<std::size_t>(t)]);
      const double area = av[f].norm();
      if (!(area > 0.0)) continue;
      const Vec3 n = av[f] / area;
      const double d = scale * depth_m[f];
      A.noalias() += area * (n * n.transpose());
      b -= area * d * n;
      worn = worn || d > 0.0;
    }
    if (!worn) continue;
    solver.compute(A);
    const Vec3 lambda = solver.eigenvalues();  // ascending
    const int keep = static_cast<int>(features.kind[i]);
    Vec3 u = Vec3::Zero();
    for (int j = 2; j >= 3 - keep; --j) {
      if (!(lambda[j] > eigenvalue_floor * lambda[2])) break;
      const Vec3 e = solver.eigenvectors().col(j);
      u += (e.dot(b) / lambda[j]) * e;
    }
    U.row(static_cast<Eigen::Index>(i)) = u.transpose();
  }
}

// Before anything moves: along each moving vertex's inward direction, the material left once
// both this vertex and the opposite surface (interpolated displacement at the ray's hit) have
// moved. Throws WornThroughError at the vertex with the least left when that is under the margin.
void check_worn_through(const MatrixX3d& X, const MatrixX3i& F, const MatrixX3d& U, double margin_m,
                        ErosionReport& report) {
  report.min_thickness_left_m = infinity;
  const TriangleGrid grid = build_triangle_grid(X, F);
  const double t_min = 1e-6 * grid.cell_m();
  std::int32_t worst = -1;
  double worst_left = infinity, worst_thickness = 0.0, worst_depth = 0.0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const Vec3 u = U.row(i).transpose();
    const double move = u.norm();
    if (!(move > 0.0)) continue;
    const Vec3 dir = u / move;
    const Vec3 o = X.row(i).transpose();
    const RayHit hit = cast_ray(grid, X, F, o, dir, static_cast<std::int32_t>(i), t_min);
    if (hit.tri < 0) continue;  // a closed mesh always has an opposite side; rounding at a grazing ray
    const Vec3 u_opposite = (1.0 - hit.u - hit.v) * U.row(F(hit.tri, 0)).transpose() +
                            hit.u * U.row(F(hit.tri, 1)).transpose() + hit.v * U.row(F(hit.tri, 2)).transpose();
    const double depth = move + std::max(0.0, -dir.dot(u_opposite));
    const double left = hit.t - depth;
    if (left < report.min_thickness_left_m) {
      report.min_thickness_left_m = left;
      report.min_thickness_at_m = o;
    }
    if (left < margin_m && left < worst_left) {
      worst = static_cast<std::int32_t>(i);
      worst_left = left;
      worst_thickness = hit.t;
      worst_depth = depth;
    }
  }
  if (worst >= 0) {
    const Vec3 at = row(X, worst);
    throw WornThroughError("erosion: the blade wears through near " + format_mm(at) + " (vertex " +
                               std::to_string(worst) + "): " + format_mm(worst_thickness) +
                               " of material is left along the inward direction and " + format_mm(worst_depth) +
                               " would be removed",
                           worst, at, worst_thickness, worst_depth);
  }
}

// Tangential smoothing: Jacobi umbrella iterations whose moves are projected so they cannot
// change the shape to first order (tangent plane of the area-weighted normal for a face vertex,
// the ridge line made normal to it for a ridge vertex, nothing for a corner), bounded like a
// sub-step, and undone if they would flip or collapse a triangle.
void smooth(MatrixX3d& X, const MatrixX3i& F, const MeshFeatures& features, const Incidence& inc,
            const ErosionOptions& options, std::vector<Vec3>& av) {
  const std::size_t nv = inc.triangles.start.size() - 1;
  MatrixX3d T(static_cast<Eigen::Index>(nv), 3);
  for (int iteration = 0; iteration < options.smoothing_iterations; ++iteration) {
    const std::vector<double> h = vertex_min_altitude_m(X, F, inc.triangles, av);
    bool moved = false;
    for (std::size_t i = 0; i < nv; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const Vec3 x = X.row(ii).transpose();
      Vec3 normal = Vec3::Zero();
      for (auto t = inc.triangles.start[i]; t < inc.triangles.start[i + 1]; ++t)
        normal += av[static_cast<std::size_t>(inc.triangles.tri[static_cast<std::size_t>(t)])];
      Vec3 move = Vec3::Zero();
      const double nn = normal.norm();
      if (features.kind[i] == VertexKind::face && nn > 0.0) {
        normal /= nn;
        Vec3 mean = Vec3::Zero();
        for (auto k = inc.neighbours.start[i]; k < inc.neighbours.start[i + 1]; ++k)
          mean += row(X, inc.neighbours.vertex[static_cast<std::size_t>(k)]);
        mean /= static_cast<double>(inc.neighbours.start[i + 1] - inc.neighbours.start[i]);
        const Vec3 d = options.smoothing_weight * (mean - x);
        move = d - d.dot(normal) * normal;
      } else if (features.kind[i] == VertexKind::ridge && nn > 0.0) {
        normal /= nn;
        const Vec3 a = row(X, features.ridge_neighbours[i][0]), b = row(X, features.ridge_neighbours[i][1]);
        Vec3 line = b - a;
        line -= line.dot(normal) * normal;
        const double len = line.norm();
        if (len > 0.0) {
          line /= len;
          move = (options.smoothing_weight * (0.5 * (a + b) - x)).dot(line) * line;
        }
      }
      const double m = move.norm();
      if (m < options.smoothing_dead_zone_fraction * h[i]) {
        move.setZero();
      } else {
        if (m > options.max_step_fraction * h[i]) move *= options.max_step_fraction * h[i] / m;
        moved = true;
      }
      T.row(ii) = move.transpose();
    }
    if (!moved) return;
    MatrixX3d X_try = X + T;
    std::vector<Vec3> av_try = area_vectors_m2(X_try, F);
    if (first_bad_triangle(av, av_try, features, options.min_area_fraction).tri >= 0) return;
    X.swap(X_try);
    av.swap(av_try);
  }
}

void check_options(const ErosionOptions& o) {
  if (!(o.max_step_fraction > 0.0 && o.max_step_fraction <= 1.0))
    throw Error("erode: max_step_fraction must be in (0, 1]");
  if (!(o.min_area_fraction >= 0.0 && o.min_area_fraction < 1.0))
    throw Error("erode: min_area_fraction must be in [0, 1)");
  if (o.max_substeps < 1) throw Error("erode: max_substeps must be at least 1");
  if (!(o.smoothing_weight >= 0.0 && o.smoothing_weight <= 1.0))
    throw Error("erode: smoothing_weight must be in [0, 1]");
  if (o.smoothing_iterations < 0) throw Error("erode: smoothing_iterations must not be negative");
  if (!(o.smoothing_dead_zone_fraction >= 0.0)) throw Error("erode: smoothing_dead_zone_fraction must not be negative");
  if (!(o.eigenvalue_floor > 0.0 && o.eigenvalue_floor < 1.0)) throw Error("erode: eigenvalue_floor must be in (0, 1)");
  if (!(o.worn_through_margin_m >= 0.0)) throw Error("erode: worn_through_margin_m must not be negative");
}

}  // namespace

MatrixX3d erosion_displacement_m(const MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                                 const std::vector<double>& wear_depth_m, const ErosionOptions& options) {
  check_indices(V, F, "erosion_displacement_m");
  if (features.kind.size() != static_cast<std::size_t>(V.rows()) || wear_depth_m.size() != static_cast<std::size_t>(F.rows()))
    throw Error("erosion_displacement_m: the features or depths belong to a different mesh");
  const std::vector<Vec3> av = area_vectors_m2(V, F);
  const Incidence inc = build_incidence(V.rows(), F);
  MatrixX3d U;
  offset_displacement(features, inc, av, wear_depth_m, 1.0, options.eigenvalue_floor, U);
  return U;
}

ErosionReport erode(MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                    const std::vector<double>& wear_depth_m, const ErosionOptions& options) {
  check_indices(V, F, "erode");
  check_options(options);
  const auto nf = static_cast<std::size_t>(F.rows());
  if (features.kind.size() != static_cast<std::size_t>(V.rows()) ||
      features.ridge_neighbours.size() != features.kind.size() || features.original_area_m2.size() != nf ||
      features.original_normal.size() != nf)
    throw Error("erode: the features were detected on a different mesh");
  if (wear_depth_m.size() != nf)
    throw Error("erode: " + std::to_string(wear_depth_m.size()) + " wear depths for " + std::to_string(nf) +
                " triangles");

  ErosionReport report;
  std::size_t deepest = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!(wear_depth_m[f] >= 0.0) || !std::isfinite(wear_depth_m[f]))
      throw Error("erode: wear depth of triangle " + std::to_string(f) + " is negative or not finite");
    if (wear_depth_m[f] > wear_depth_m[deepest]) deepest = f;
  }
  report.max_depth_m = wear_depth_m[deepest];
  report.volume_before_m3 = mesh_volume_m3(V, F);

  // Work on a copy so that every throw leaves V as it was.
  MatrixX3d X = V;
  std::vector<Vec3> av = area_vectors_m2(X, F);
  for (std::size_t f = 0; f < nf; ++f) report.expected_volume_m3 += wear_depth_m[f] * av[f].norm();
  const Incidence inc = build_incidence(X.rows(), F);

  MatrixX3d U;
  offset_displacement(features, inc, av, wear_depth_m, 1.0, options.eigenvalue_floor, U);
  check_worn_through(X, F, U, options.worn_through_margin_m, report);

  // remaining: the fraction of every W_E still to apply. Offsetting is linear in the depth for
  // fixed planes, so a sub-step applies `fraction` of U and then re-linearises on the new planes.
  double remaining = report.max_depth_m > 0.0 ? 1.0 : 0.0;
  while (remaining > 0.0) {
    if (report.substeps == options.max_substeps)
      throw Error("erode: more than " + std::to_string(options.max_substeps) +
                  " sub-steps needed; the mesh is too coarse or too distorted for this wear depth");
    if (report.substeps > 0)
      offset_displacement(features, inc, av, wear_depth_m, remaining, options.eigenvalue_floor, U);
    const std::vector<double> h = vertex_min_altitude_m(X, F, inc.triangles, av);
    double fraction = 1.0;
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const double move = U.row(i).norm(), limit = options.max_step_fraction * h[static_cast<std::size_t>(i)];
      if (move > limit) fraction = std::min(fraction, limit / move);
    }
    MatrixX3d X_try;
    std::vector<Vec3> av_try;
    for (int halvings = 0;; ++halvings) {
      X_try = X + fraction * U;
      av_try = area_vectors_m2(X_try, F);
      const BadTriangle bad = first_bad_triangle(av, av_try, features, options.min_area_fraction);
      if (bad.tri < 0) break;
      // After 40 halvings the step is far below rounding of the positions: the triangle is
      // already at the collapse limit (a thin part worn almost away) and the mesh needs remeshing.
      if (halvings == 40)
        throw ErosionStuckError(
            "erode: triangle " + std::to_string(bad.tri) + " near " + format_mm(triangle_centroid_m(X, F, bad.tri)) +
                (bad.flipped ? " would flip" : " would shrink below the allowed fraction of its original area") +
                " however small the sub-step",
            bad.tri, triangle_centroid_m(X, F, bad.tri), bad.flipped);
      fraction *= 0.5;
    }
    X.swap(X_try);
    av.swap(av_try);
    remaining = fraction >= 1.0 ? 0.0 : remaining * (1.0 - fraction);
    ++report.substeps;
    if (options.smoothing_iterations > 0 && options.smoothing_weight > 0.0)
      smooth(X, F, features, inc, options, av);
  }

  report.volume_after_m3 = mesh_volume_m3(X, F);
  report.min_quality = min_triangle_quality(X, F);
  report.max_depth_at_m = triangle_centroid_m(X, F, static_cast<Eigen::Index>(deepest));
  V.swap(X);
  return report;
}

}  // namespace wearstep
