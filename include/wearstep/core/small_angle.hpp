#pragma once
// cos t and sin t / t of a small angle by their Taylor series in x = t^2, through x^5. For
// x <= 0.0025 (|t| <= 0.05) the first term left out is below 6e-25 (cos) and 4e-26 (sin t / t,
// relative): exact to rounding, at a fraction of a libm call. The time loop turns particles and
// contact normals by far less than that per step.

namespace wearstep {

constexpr double small_angle_x_max = 0.0025;  // largest t^2 the series are used for

inline double cos_series(double x) {
  return 1.0 - x * (1.0 / 2 - x * (1.0 / 24 - x * (1.0 / 720 - x * (1.0 / 40320 - x * (1.0 / 3628800)))));
}

inline double sinc_series(double x) {
  return 1.0 - x * (1.0 / 6 - x * (1.0 / 120 - x * (1.0 / 5040 - x * (1.0 / 362880 - x * (1.0 / 39916800)))));
}

}  // namespace wearstep
