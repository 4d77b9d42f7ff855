#pragma once
// From a window's mean power per triangle to the field the wear law multiplies by its
// coefficient (docs/physics.md section 7): the paper's power per triangle, or power per unit
// area, either as tallied or averaged over a disc on the blade surface that never crosses a
// feature edge; and the statistic of that field that calibrates the coefficient. Pure functions
// over V/F meshes.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "wearstep/core/types.hpp"
#include "wearstep/wear/mesh_features.hpp"

namespace wearstep {

// The face region of each triangle (#F): triangles joined through edges that are not feature
// edges share a region. Regions are numbered 0, 1, ... in order of their lowest triangle.
std::vector<std::int32_t> face_regions(const MatrixX3i& F, const MeshFeatures& features);

// For each triangle (#F), its neighbours across its three edges (-1 across a feature edge).
// Throws Error unless every edge has exactly two triangles.
std::vector<std::array<std::int32_t, 3>> smooth_neighbours(const MatrixX3i& F, const MeshFeatures& features);

// The triangles of the disc of radius length_m around triangle f: those reached from f through
// non-feature edges, each within length_m of f's centroid (centroid to centroid), f first and
// the rest in the order a breadth-first walk finds them (a fixed order, whatever the threads).
std::vector<std::int32_t> surface_disc(const std::vector<Vec3>& centroid_m,
                                       const std::vector<std::array<std::int32_t, 3>>& neighbours, std::int32_t f,
                                       double length_m);

struct SmoothedDensity {
  std::vector<double> density_W_m2;          // #F, power per unit area after smoothing
  std::vector<std::int32_t> disc_triangles;  // #F, triangles averaged into each value
};

// Power per unit area averaged over each triangle's disc (sum of the disc's power over the
// sum of its area), then scaled per face region so that sum(density A) over the region equals
// sum(power_W) over it: smoothing moves power within a face, never across a feature edge, and
// never changes a face's total (the erosion's mass balance still closes). A field of constant
// density is unchanged. length_m > 0; area_m2 (#F, > 0) of V/F.
SmoothedDensity smooth_power_density(const MatrixX3d& V, const MatrixX3i& F, const MeshFeatures& features,
                                     const std::vector<double>& power_W, const std::vector<double>& area_m2,
                                     double length_m);

// The statistic of a field that calibrates the wear coefficient: "max" (the largest value, the
// paper's hottest triangle; the first of equals) or "percentile" (the smallest value below which
// at least `percentile` per cent of the area of the triangles with a positive value lies). Its
// triangle is where it is attained; -1 and 0 when no value is above zero.
struct CalibrationPoint {
  std::int32_t triangle = -1;
  double value = 0.0;
};
CalibrationPoint calibration_point(const std::vector<double>& field, const std::vector<double>& area_m2,
                                   const std::string& rule, double percentile);

}  // namespace wearstep
