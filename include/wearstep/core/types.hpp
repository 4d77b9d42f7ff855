#pragma once
// Basic vector types and small math shared by every layer.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace wearstep {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Quat = Eigen::Quaterniond;
// Triangle meshes in libigl style: V is #V x 3 vertex positions, F is #F x 3 vertex indices
// (counter-clockwise seen from outside, so (v1-v0) x (v2-v0) points outward).
using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

constexpr double pi = 3.14159265358979323846;

inline double sphere_volume_m3(double radius_m) { return 4.0 / 3.0 * pi * radius_m * radius_m * radius_m; }

}  // namespace wearstep
