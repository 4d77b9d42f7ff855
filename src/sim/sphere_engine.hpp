#pragma once
// The sphere engine: velocity Verlet with no orientation work. One time step is a half kick
// and drift, the seam crossing (half bowl), a neighbour-list rebuild when due, and one force
// walk per thread range that sums each particle's forces in a fixed order and gives it its
// second half kick at once. In the full bowl the walk also does the next step's half kick and
// drift while the particle's data are at hand (a fusion for speed, the same arithmetic as a
// separate drift pass), and the constructor does the first step's: so a full-bowl step starts
// with its drift done, and the state keeps the end-of-step positions until the walk writes them.
#include <cstdint>
#include <vector>

#include "engine_parts.hpp"
#include "sphere_ranges.hpp"

namespace wearstep::engine {

class SphereEngine final : public EngineBase {
 public:
  SphereEngine(const Scene& scene, State& state);
  void time_step(double blade_angle_after_rad, bool publish_state) override;

 private:
  // Phases of a step.
  double drift_and_wrap();         // half bowl: half kick and drift, then the seam crossing
  void take_drifted_positions();   // full bowl, before a rebuild: the walk's drift into the state
  void after_rebuild() override { ranges_.plan(pairs_.list, n_); }
  template <bool Seam>
  double force_walk(double angle_rad);  // returns the largest squared speed after the kick
  // Half kick and drift of every particle into its packed record (and, if write_positions, the
  // state); returns the largest squared displacement since the last rebuild, and says whether
  // a particle left y >= 0.
  double drift_all(bool write_positions, bool* crossed_seam);

  // Parts of the walk.
  struct PairEval {  // one pair's contributions on a and on b
    Contribution on_a, on_b;
    bool b_gets = true;  // false for a particle touching its own image
    double overlap_m = 0.0;
  };
  template <bool Seam>
  [[gnu::always_inline]] inline bool evaluate_pair(std::size_t k, std::size_t a, PairEval& ev);
  [[gnu::always_inline]] inline ContactOutput pair_law(std::size_t k, double overlap_m, const Vec3& n, const Vec3& arm_a,
                                                       const Vec3& arm_b, const Kinematics& A, const Kinematics& B);
  template <bool Seam>
  void evaluate_crossing_pairs(std::int64_t& touching, double& max_overlap);
  template <bool Seam>
  void walk_range(std::size_t r, const BladePose& pose, WallTally& wt, std::int64_t& touching, double& max_overlap,
                  double& max_speed2, double& max_disp2);
  inline void wall_forces(std::size_t p, const BladePose& pose, Vec3& f, Vec3& t, WallTally& tally);
  inline void prefetch_partners(std::size_t p) const;
  inline void accelerations(std::size_t p, const Vec3& f, const Vec3& t, Vec3& a, Vec3& alpha) const;
  // Half kick and drift of particle p from its end-of-step accelerations, velocities and
  // position: writes its packed record and its force sum (gravity), raises max_disp2; returns
  // the new position.
  [[gnu::always_inline]] inline Vec3 drift(std::size_t p, const Vec3& a, const Vec3& alpha, const Vec3& v,
                                           const Vec3& w, const Vec3& x, double radius_m, double& max_disp2);
  static constexpr std::size_t prefetch_ahead = 4;

  // Each particle's force and torque so far in the step: gravity (set by the drift), then the
  // parts of its pairs with lower partners (one cache line each).
  struct alignas(64) ForceSum {
    Vec3 force_N, torque_N_m;
  };
  std::vector<ForceSum> sum_;
  SphereRanges ranges_;
  // Full bowl: the next step's drift is done (into kin_ and sum_; the state keeps the
  // end-of-step positions), with this largest squared displacement since the rebuild.
  double walk_max_disp2_ = 0.0;
  // This step's walk writes the state's particle arrays (Engine::time_step's publish_state).
  bool publish_ = true;
};

}  // namespace wearstep::engine
