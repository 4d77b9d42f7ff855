// Coulomb friction of super-quadric contacts in the time loop, against the block on an incline:
// tilting gravity by theta makes the floor an incline, on which a block sticks when tan(theta)
// < mu and otherwise slides at g (sin theta - mu cos theta) (docs/physics.md section 2: the
// tangential spring with history and its Coulomb cap). The blocks are flat super-quadrics
// (blockiness 4) lying on their flat face, given a million times their moments of inertia: one
// contact point per pair lets a blocky face roll on another like a rocker (a block left on the
// incline rocks on without end, its centre within 2 um), which is the model's, not friction's;
// without rotation the blocks are the textbook's.
#include <catch2/catch.hpp>
#include <cmath>

#include "fixtures.hpp"

#include "wearstep/shape/superquadric.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/scene.hpp"

using namespace wearstep;
using namespace wearstep::test;

namespace {

const SuperQuadric block{0.75e-3, 0.6e-3, 0.375e-3, 4.0};
constexpr double density = 2500.0, g = 9.81;

// Gravity of magnitude g tilted by theta about y: the floor is then an incline rising towards -x.
Vec3 tilted_gravity(double theta) { return Vec3(g * std::sin(theta), 0.0, -g * std::cos(theta)); }

struct Run {
  State s;
  Scene sc;
};

// Blocks stacked flat on the floor at rest, each face on the one below (zero overlap).
Run stacked_blocks(int count, double theta, double wall_friction, double particle_friction) {
  Run r;
  for (int i = 0; i < count; ++i) {
    add_superquadric(r.s, block, Vec3(0.0, 0.0, (2 * i + 1) * block.c_m), Quat::Identity(), density);
    r.s.particles.inertia_kg_m2[static_cast<std::size_t>(i)] *= 1e6;
  }
  const double m = r.s.particles.mass_kg[0];
  const ContactParameters wall = make_contact_law(2000.0, 2.0 / 7.0, 0.5, wall_friction, 1.0);
  const ContactParameters pair = make_contact_law(2000.0, 2.0 / 7.0, 0.5, particle_friction, 1.0);
  r.sc = floor_scene(wall, pi * std::sqrt(0.5 * m / 2000.0) / 20.0);
  r.sc.particle_law = pair;
  r.sc.gravity_m_s2 = tilted_gravity(theta);
  r.sc.superquadric = true;
  return r;
}

// Runs for t_s and returns the x velocities averaged over the last half (the bounce of the start
// has died out by then).
std::vector<double> mean_late_vx(Run& r, double t_s, std::vector<double>* x_at_half = nullptr) {
  Engine engine(r.sc, r.s);
  const auto steps = static_cast<long>(std::ceil(t_s / r.sc.dt_s));
  const std::size_t n = r.s.particles.size();
  std::vector<double> sum(n, 0.0);
  long counted = 0;
  for (long i = 0; i < steps; ++i) {
    engine.time_step(0.0);
    if (i == steps / 2 && x_at_half)
      for (std::size_t p = 0; p < n; ++p) x_at_half->push_back(r.s.particles.x_m[p].x());
    if (i >= steps / 2) {
      for (std::size_t p = 0; p < n; ++p) sum[p] += r.s.particles.v_m_s[p].x();
      ++counted;
    }
  }
  for (double& v : sum) v /= static_cast<double>(counted);
  return sum;
}

}  // namespace

TEST_CASE("a super-quadric block sticks on the floor below the friction angle and slides above it at g (sin - mu cos)",
          "[superquadric][engine][physics]") {
  SECTION("tan(theta) = 0.31 < mu = 0.4: it stays where it is") {
    Run r = stacked_blocks(1, 0.3, 0.4, 0.4);
    std::vector<double> x_half;
    const std::vector<double> vx = mean_late_vx(r, 0.1, &x_half);
    // A spring that lost its history between steps would hold it by k_t v dt + c_t v alone, and
    // it would creep at m g sin(theta) / (k_t dt + c_t), about 0.3 mm/s.
    CHECK(std::abs(vx[0]) < 1e-6);
    CHECK(std::abs(r.s.particles.x_m[0].x() - x_half[0]) < 1e-8);
  }
  SECTION("tan(theta) = 0.55 > mu = 0.4: it slides with the analytic acceleration") {
    const double theta = 0.5;
    Run r = stacked_blocks(1, theta, 0.4, 0.4);
    const double a = g * (std::sin(theta) - 0.4 * std::cos(theta));  // 1.2596 m/s^2
    // Acceleration from the velocity at two times (no start-up transient in the difference).
    Engine engine(r.sc, r.s);
    const double t1 = 0.02, t2 = 0.06;
    double v1 = 0.0;
    const auto steps = static_cast<long>(std::ceil(t2 / r.sc.dt_s));
    const auto step1 = static_cast<long>(std::ceil(t1 / r.sc.dt_s));
    for (long i = 1; i <= steps; ++i) {
      engine.time_step(0.0);
      if (i == step1) v1 = r.s.particles.v_m_s[0].x();
    }
    const double measured = (r.s.particles.v_m_s[0].x() - v1) / ((steps - step1) * r.sc.dt_s);
    CHECK(measured == Approx(a).epsilon(0.01));
    // Sliding, not rolling: the block stays flat to a few mrad.
    const Vec3 axis = particle_orientation(r.s.particles, 0) * Vec3::UnitZ();
    CHECK(std::abs(axis.z()) > 1.0 - 1e-4);
  }
}

TEST_CASE("a super-quadric block on another sticks or slides by the pair friction, the pair on the floor by the wall's",
          "[superquadric][engine][physics]") {
  const double theta = 0.5;  // tan = 0.546
  SECTION("pair mu 0.6, wall mu 0.4: the top rides on the bottom, both slide on the floor") {
    Run r = stacked_blocks(2, theta, 0.4, 0.6);
    std::vector<double> x_half;
    mean_late_vx(r, 0.06, &x_half);
    const auto& P = r.s.particles;
    // Together: g (sin - mu_wall cos); the top needs mu_wall m g cos of friction, below 0.6 m g cos.
    const double a = g * (std::sin(theta) - 0.4 * std::cos(theta));
    const double t_half = 0.03;  // (from the middle of the run to its end)
    const double moved_bottom = P.x_m[0].x() - x_half[0], moved_top = P.x_m[1].x() - x_half[1];
    CHECK(moved_bottom > 0.5 * a * t_half * t_half);  // it slides (more than from rest in t_half)
    CHECK(std::abs(moved_top - moved_bottom) < 1e-3 * moved_bottom);
    CHECK(P.v_m_s[1].x() == Approx(P.v_m_s[0].x()).epsilon(1e-3));
  }
  SECTION("pair mu 0.2, wall mu 0.6: the bottom sticks on the floor, the top slides on it") {
    Run r = stacked_blocks(2, theta, 0.6, 0.2);
    Engine engine(r.sc, r.s);
    // (The top slides off the bottom's 0.75 mm half-length after 0.022 s.)
    const double t1 = 0.004, t2 = 0.016;
    double v1 = 0.0;
    const auto steps = static_cast<long>(std::ceil(t2 / r.sc.dt_s));
    const auto step1 = static_cast<long>(std::ceil(t1 / r.sc.dt_s));
    double xb1 = 0.0;
    for (long i = 1; i <= steps; ++i) {
      engine.time_step(0.0);
      if (i == step1) {
        v1 = r.s.particles.v_m_s[1].x();
        xb1 = r.s.particles.x_m[0].x();
      }
    }
    const auto& P = r.s.particles;
    const double a_top = g * (std::sin(theta) - 0.2 * std::cos(theta));  // 2.98 m/s^2
    CHECK((P.v_m_s[1].x() - v1) / ((steps - step1) * r.sc.dt_s) == Approx(a_top).epsilon(0.01));
    // The bottom carries m g (sin + 0.2 cos) = 0.66 m g of load against a cap of 0.6 (2 m g cos) = 1.05 m g.
    CHECK(std::abs(P.x_m[0].x() - xb1) < 1e-8);
    CHECK(std::abs(P.v_m_s[0].x()) < 1e-6);
  }
}
