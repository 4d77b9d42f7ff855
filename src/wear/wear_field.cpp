// The wear field: power per unit area, its smoothing over surface discs bounded by feature
// edges, and the calibration statistic (wear/wear_field.hpp).
#include "wearstep/wear/wear_field.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include "wearstep/core/error.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/wear/wear_law.hpp"

namespace wearstep {

std::vector<std::array<std::int32_t, 3>> smooth_neighbours(const MatrixX3i& F, const MeshFeatures& features) {
  // Half-edges keyed by their undirected vertex pair; sorting pairs the two sides of each edge.
  struct HalfEdge {
    std::uint64_t key;
    std::int32_t tri, slot;
  };
  std::vector<HalfEdge> half;
  half.reserve(static_cast<std::size_t>(3 * F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = F(f, k), b = F(f, (k + 1) % 3);
      const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
      half.push_back({(lo << 32) | hi, static_cast<std::int32_t>(f), k});
    }
  std::sort(half.begin(), half.end(),
            [](const HalfEdge& x, const HalfEdge& y) { return x.key != y.key ? x.key < y.key : x.tri < y.tri; });
  std::vector<std::array<std::int32_t, 3>> out(static_cast<std::size_t>(F.rows()), {-1, -1, -1});
  for (std::size_t e = 0; e < half.size(); e += 2) {
    if (e + 1 >= half.size() || half[e + 1].key != half[e].key || (e + 2 < half.size() && half[e + 2].key == half[e].key))
      throw Error("wear field: the blade mesh is not a closed 2-manifold (an edge of triangle " +
                  std::to_string(half[e].tri) + " has not exactly two triangles)");
    const std::array<std::int32_t, 2> edge{static_cast<std::int32_t>(half[e].key >> 32),
                                           static_cast<std::int32_t>(half[e].key & 0xffffffffu)};
    if (std::binary_search(features.feature_edges.begin(), features.feature_edges.end(), edge)) continue;
    out[static_cast<std::size_t>(half[e].tri)][static_cast<std::size_t>(half[e].slot)] = half[e + 1].tri;
    out[static_cast<std::size_t>(half[e + 1].tri)][static_cast<std::size_t>(half[e + 1].slot)] = half[e].tri;
  }
  return out;
}

std::vector<std::int32_t> face_regions(const MatrixX3i& F, const MeshFeatures& features) {
  const auto nb = smooth_neighbours(F, features);
  std::vector<std::int32_t> region(nb.size(), -1), stack;
  std::int32_t next = 0;
  for (std::size_t f0 = 0; f0 < nb.size(); ++f0) {
    if (region[f0] >= 0) continue;
    region[f0] = next;
    stack.assign(1, static_cast<std::int32_t>(f0));
    while (!stack.empty()) {
      const std::int32_t f = stack.back();
      stack.pop_back();
      for (const std::int32_t g : nb[static_cast<std::size_t>(f)])
        if (g >= 0 && region[static_cast<std::size_t>(g)] < 0) {
          region[static_cast<std::size_t>(g)] = next;
          stack.push_back(g);
        }
    }
    ++next;
  }
  return region;
}

std::vector<std::int32_t> surface_disc(const std::vector<Vec3>& centroid_m,
                                       const std::vector<std::array<std::int32_t, 3>>& neighbours, std::int32_t f,
                                       double length_m) {
  const double r2 = length_m * length_m;
  const Vec3 c = centroid_m[static_cast<std::size_t>(f)];
  std::vector<std::int32_t> disc{f};
  // The disc is small (tens to hundreds of triangles): a linear look-up of what it holds is
  // cheaper than a mesh-sized visited array per triangle.
  for (std::size_t head = 0; head < disc.size(); ++head)
    for (const std::int32_t g : neighbours[static_cast<std::size_t>(disc[head])]) {
      if (g < 0 || (centroid_m[static_cast<std::size_t>(g)] - c).squaredNorm() > r2) continue;
      if (std::find(disc.begin(), disc.end(), g) == disc.end()) disc.push_back(g);
    }
  return disc;
}

SmoothedDensity smooth_power_density(const MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                                     const std::vector<double>& power_W, const std::vector<double>& area_m2,
                                     double length_m) {
  const auto nf = static_cast<std::size_t>(F.rows());
  if (power_W.size() != nf || area_m2.size() != nf)
    throw Error("smooth_power_density: power and area need one value per triangle");
  if (!(length_m > 0.0)) throw Error("smooth_power_density: the smoothing length must be above zero");
  const auto nb = smooth_neighbours(F, features);
  std::vector<Vec3> centroid(nf);
  for (std::size_t f = 0; f < nf; ++f) centroid[f] = triangle_centroid_m(V, F, static_cast<Eigen::Index>(f));

  SmoothedDensity out;
  out.density_W_m2.assign(nf, 0.0);
  out.disc_triangles.assign(nf, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t f = 0; f < nf; ++f) {
    const std::vector<std::int32_t> disc = surface_disc(centroid, nb, static_cast<std::int32_t>(f), length_m);
    double p = 0.0, a = 0.0;
    for (const std::int32_t g : disc) {
      p += power_W[static_cast<std::size_t>(g)];
      a += area_m2[static_cast<std::size_t>(g)];
    }
    out.density_W_m2[f] = p / a;
    out.disc_triangles[f] = static_cast<std::int32_t>(disc.size());
  }

  // Each face keeps its total power: the disc means near a face's border lean on fewer
  // triangles, so the sum of density x area over a face differs from the tallied sum a little.
  const std::vector<std::int32_t> region = face_regions(F, features);
  const auto n_regions = static_cast<std::size_t>(*std::max_element(region.begin(), region.end()) + 1);
  std::vector<double> tallied(n_regions, 0.0), smoothed(n_regions, 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    tallied[static_cast<std::size_t>(region[f])] += power_W[f];
    smoothed[static_cast<std::size_t>(region[f])] += out.density_W_m2[f] * area_m2[f];
  }
  for (std::size_t f = 0; f < nf; ++f) {
    const auto r = static_cast<std::size_t>(region[f]);
    if (smoothed[r] > 0.0) out.density_W_m2[f] *= tallied[r] / smoothed[r];
  }
  return out;
}

CalibrationPoint calibration_point(const std::vector<double>& field, const std::vector<double>& area_m2,
                                   const std::string& rule, double percentile) {
  CalibrationPoint best;
  if (rule == "max") {
    const HottestTriangle hot = hottest_triangle(field);
    return {hot.triangle, hot.power_W};
  }
  if (rule != "percentile") throw Error("calibration_point: unknown rule '" + rule + "' (max or percentile)");
  if (!(percentile > 0.0 && percentile <= 100.0))
    throw Error("calibration_point: the percentile must be in (0, 100]");
  if (area_m2.size() != field.size()) throw Error("calibration_point: one area per value needed");
  std::vector<std::int32_t> order;
  double total = 0.0;
  for (std::size_t f = 0; f < field.size(); ++f)
    if (field[f] > 0.0) {
      order.push_back(static_cast<std::int32_t>(f));
      total += area_m2[f];
    }
  if (order.empty()) return best;
  std::sort(order.begin(), order.end(), [&](std::int32_t x, std::int32_t y) {
    const double a = field[static_cast<std::size_t>(x)], b = field[static_cast<std::size_t>(y)];
    return a != b ? a < b : x < y;
  });
  const double target = percentile / 100.0 * total;
  double below = 0.0;
  for (const std::int32_t f : order) {
    below += area_m2[static_cast<std::size_t>(f)];
    if (below >= target) return {f, field[static_cast<std::size_t>(f)]};
  }
  return {order.back(), field[static_cast<std::size_t>(order.back())]};
}

}  // namespace wearstep
