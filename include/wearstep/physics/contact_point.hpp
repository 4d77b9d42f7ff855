#pragma once
// Where a sphere's contact force acts: the contact point sits in the middle of the overlap.
#include "wearstep/core/types.hpp"

namespace wearstep {

struct ContactPoint {
  Vec3 arm;        // from the particle centre to the contact point
  Vec3 velocity;   // the particle's material velocity there
};

// Velocity of the material point at `arm` of a body moving with v and omega.
inline Vec3 point_velocity(const Vec3& arm, const Vec3& v, const Vec3& omega) { return v + omega.cross(arm); }

// `n` points from the other body towards the particle.
inline ContactPoint sphere_contact_point(double radius_m, double overlap_m, const Vec3& n, const Vec3& v,
                                         const Vec3& omega) {
  const Vec3 arm = -(radius_m - 0.5 * overlap_m) * n;
  return {arm, v + omega.cross(arm)};
}

// Rotation about +z by the angle whose cosine and sine are c and s.
inline Vec3 rotate_z(const Vec3& v, double c, double s) {
  return Vec3(c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z());
}

}  // namespace wearstep
