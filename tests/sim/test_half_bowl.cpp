// The half bowl (bowl.symmetry = half): the seam's pair list against brute force, a half-bowl run
// against the full run of a mirror-symmetric bed, the mesh pairing, and the command line
// (determinism, restarts, conversions and refusals).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <set>
#include <tuple>

#include "cli_fixture.hpp"
#include "fixtures.hpp"
#include "wearstep/contact/neighbour_list.hpp"
#include "wearstep/contact/superquadric_pair.hpp"
#include "wearstep/core/random.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/half_bowl.hpp"
#include "wearstep/sim/init.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/sim/time_step.hpp"

using namespace wearstep;
using namespace wearstep::test;

TEST_CASE("the blade mesh maps onto itself under the half turn", "[half]") {
  const TriangleMesh m = build_blade_mesh(0.0398, 0.002, 0.007, 0.0001, 0.0005);
  const std::vector<std::int32_t> image = half_turn_triangles(m.V_m, m.F, 1e-7);
  for (std::size_t t = 0; t < image.size(); ++t) {
    const auto u = static_cast<std::size_t>(image[t]);
    REQUIRE(image[u] == static_cast<std::int32_t>(t));  // an involution
    // The same triangle, turned: every vertex of u is the image of a vertex of t.
    for (int c = 0; c < 3; ++c) {
      const Vec3 v = half_turn(m.V_m.row(m.F(u, c)).transpose());
      double best = 1.0;
      for (int d = 0; d < 3; ++d) best = std::min(best, (v - m.V_m.row(m.F(t, d)).transpose()).norm());
      REQUIRE(best < 1e-12);
    }
  }
  // A mesh that is not symmetric is refused by name.
  TriangleMesh bent = m;
  bent.V_m(0, 0) += 1e-4;
  CHECK_THROWS_WITH(half_turn_triangles(bent.V_m, bent.F, 1e-7), Catch::Contains("has no image"));
}

namespace {

// The swirl about z given to the half bed's particles so that they cross the seam.
constexpr double swirl_rad_s = 60.0;

// A bed and its mirror image: the half bowl's particles, plus their half turns as particles
// m..2m-1. No histories; `swirl` added to every velocity.
State mirror_full(const State& half, double swirl = swirl_rad_s) {
  State full = half;
  auto& P = full.particles;
  const std::size_t m = half.particles.size();
  P.resize(2 * m);
  for (std::size_t p = 0; p < m; ++p) {
    P.v_m_s[p] += swirl * Vec3::UnitZ().cross(P.x_m[p]);
    P.force_N[p].setZero();
    P.torque_N_m[p].setZero();
  }
  for (std::size_t p = 0; p < m; ++p) {
    const std::size_t q = p + m;
    P.copy_row(q, p);
    P.id[q] = static_cast<std::int64_t>(q);
    P.x_m[q] = half_turn(P.x_m[p]);
    P.v_m_s[q] = half_turn(P.v_m_s[p]);
    P.omega_rad_s[q] = half_turn(P.omega_rad_s[p]);
    const Quat turned = Quat(0.0, 0.0, 0.0, 1.0) * particle_orientation(P, p);
    P.orientation[q] = Vec4(turned.w(), turned.x(), turned.y(), turned.z());
  }
  full.pair_history = PairHistory{};
  full.wall_history = WallHistory{};
  return full;
}

// Tiny case (`sets` on top), settled as a full bowl, cut to its half (convert_to_half_bowl),
// mirrored back to a symmetric full bed. Both run `steps` steps (blade turning, particles
// swirling across the seam); the half bowl must track the full run's particles (or their
// mirrors, after a crossing), torque and per-triangle tallies to rounding growth.
struct MirrorRun {
  std::size_t particles = 0, image_contacts = 0, self_contacts = 0;
  int crossed = 0;
  double worst_position_m = 0.0, worst_turn_rad = 0.0;
  double torque_full = 0.0, torque_half = 0.0, torque_step_diff = 0.0;
  double energy_full_J = 0.0, energy_half_J = 0.0, triangle_diff_J = 0.0, triangle_max_J = 0.0;
  bool all_in_half = true;
};

// `extra` may add particles to the half bed before it is mirrored (it gets the case); `observe`
// sees both runs after every step (step index, full state and engine, half state and engine).
using ExtraParticles = std::function<void(const Case&, State&)>;
using StepObserver = std::function<void(int, State&, Engine&, State&, Engine&)>;

MirrorRun run_mirrored(const std::vector<std::string>& sets, int steps, int meet_step_1, int meet_step_2,
                       const ExtraParticles& extra = {}, const StepObserver& observe = {}) {
  std::vector<std::string> half_sets = sets;
  half_sets.push_back("bowl.symmetry=half");
  const Case full_case = read_case_file(source_path("tests/cases/tiny.ini"), sets);
  const Case half_case = read_case_file(source_path("tests/cases/tiny.ini"), half_sets);
  const bool sq = full_case.particles.superquadric();
  InitReport rep;
  State base = initialize_state(full_case, case_to_ini(full_case), nullptr, rep);
  convert_to_half_bowl(base, 0.5 * full_case.bowl.diameter_m, sq);
  // Above the bed, two particles that meet across the seam (A with B's mirror) and one that
  // meets its own mirror on the axis: spheres, or blocky super-quadrics tilted off the axes.
  double z_top = 0.0;
  for (const Vec3& x : base.particles.x_m) z_top = std::max(z_top, x.z());
  const double z = z_top + 0.003, r = 0.00075;
  const auto add = [&](const Vec3& x, const Vec3& v, double tilt_rad) {
    if (sq) {
      add_superquadric(base, SuperQuadric{r, 0.8 * r, 0.6 * r, 4.0}, x,
                       Quat(Eigen::AngleAxisd(tilt_rad, Vec3(0.3, 1.0, 0.2).normalized())), 2500.0);
      base.particles.v_m_s.back() = v;
    } else {
      add_sphere(base, x, v, r, 2500.0);
    }
  };
  add(Vec3(0.003, 0.0008, z), Vec3(0.0, -0.5, 0.0), 0.4);
  add(Vec3(-0.003, 0.0008, z), Vec3(0.0, -0.5, 0.0), 1.1);
  add(Vec3(0.0009, 0.0, z + 0.002), Vec3(-0.3, 0.0, 0.0), 0.7);
  if (extra) extra(full_case, base);
  const State full0 = mirror_full(base);
  State full = full0;
  State half = full0;
  const std::size_t m = base.particles.size();
  half.particles.resize(m);
  full.tally.clear();
  half.tally.clear();
  const double dt = derive_time_step(full_case).dt_s;
  const Scene full_scene = make_scene(full_case, full, dt);
  const Scene half_scene = make_scene(half_case, half, dt);
  REQUIRE(half_scene.half_bowl);
  REQUIRE(half_scene.superquadric == sq);
  Engine ef(full_scene, full), eh(half_scene, half);
  MirrorRun out;
  out.particles = m;
  double angle = full.blade.angle_rad;
  for (int step = 0; step < steps; ++step) {
    angle += full_scene.blade_omega_rad_s * dt;
    ef.time_step(angle);
    eh.time_step(angle);
    if (step == meet_step_1 || step == meet_step_2) {  // A meets B's mirror, then the third its own
      eh.store_histories();
      const PairHistory& H = half.pair_history;
      for (std::size_t k = 0; k < H.size(); ++k) {
        out.image_contacts += static_cast<std::size_t>(H.image[k]);
        out.self_contacts += H.image[k] && H.id_a[k] == H.id_b[k] && H.xi_m[k].squaredNorm() > 0.0;
      }
    }
    out.torque_full += ef.last_blade_torque_N_m();
    out.torque_half += eh.last_blade_torque_N_m();
    out.torque_step_diff = std::max(out.torque_step_diff, std::abs(ef.last_blade_torque_N_m() - eh.last_blade_torque_N_m()));
    if (observe) observe(step, full, ef, half, eh);
  }
  eh.store_histories();
  ef.store_histories();
  for (std::size_t p = 0; p < m; ++p) {
    const Vec3& xh = half.particles.x_m[p];
    const double same = (xh - full.particles.x_m[p]).norm(), mirrored = (xh - full.particles.x_m[p + m]).norm();
    const bool is_mirror = mirrored < same;
    out.crossed += is_mirror;
    out.worst_position_m = std::max(out.worst_position_m, std::min(same, mirrored));
    // Super-quadrics' orientations too: the half's particle is the full one's, or its mirror's
    // (the sphere engine does not integrate orientations: a sphere has none that matters).
    if (sq) {
      const Quat qh = particle_orientation(half.particles, p);
      const Quat qf = particle_orientation(full.particles, is_mirror ? p + m : p);
      out.worst_turn_rad = std::max(out.worst_turn_rad, qh.angularDistance(qf));
    }
    out.all_in_half = out.all_in_half && xh.y() >= 0.0;
  }
  for (std::size_t t = 0; t < full.tally.shear_energy_J.size(); ++t) {
    out.energy_full_J += full.tally.shear_energy_J[t];
    out.energy_half_J += half.tally.shear_energy_J[t];
    out.triangle_diff_J = std::max(out.triangle_diff_J, std::abs(full.tally.shear_energy_J[t] - half.tally.shear_energy_J[t]));
    out.triangle_max_J = std::max(out.triangle_max_J, full.tally.shear_energy_J[t]);
  }
  return out;
}

void check_mirrored(const MirrorRun& r, double position_tol_m, double turn_tol_rad, double relative_tol, int min_crossed = 3) {
  INFO(r.particles << " particles in the half, " << r.crossed << " crossed the seam an odd number of times; worst position "
         << r.worst_position_m << " m, worst orientation " << r.worst_turn_rad << " rad; torque " << r.torque_full << " vs "
         << r.torque_half << " (largest step difference " << r.torque_step_diff << "); shear energy " << r.energy_full_J
         << " vs " << r.energy_half_J << " J, largest triangle difference " << r.triangle_diff_J << " of "
         << r.triangle_max_J << "; image contacts stored " << r.image_contacts << ", of them with the own mirror "
         << r.self_contacts);
  CHECK(r.all_in_half);
  // Contacts across the seam (and with a particle's own mirror) were exercised and stored.
  CHECK(r.image_contacts >= 2);
  CHECK(r.self_contacts >= 1);
  CHECK(r.crossed >= min_crossed);
  CHECK(r.worst_position_m < position_tol_m);
  CHECK(r.worst_turn_rad <= turn_tol_rad);
  CHECK(std::abs(r.torque_half - r.torque_full) <= relative_tol * std::abs(r.torque_full));
  REQUIRE(r.energy_full_J > 0.0);
  CHECK(std::abs(r.energy_half_J - r.energy_full_J) <= relative_tol * r.energy_full_J);
  CHECK(r.triangle_diff_J <= relative_tol * r.triangle_max_J);
}

}  // namespace

TEST_CASE("a half-bowl run follows the full run of a mirror-symmetric bed", "[half][physics]") {
  // 1 nm after 4000 steps: rounding growth only.
  check_mirrored(run_mirrored({}, 4000, 30, 110), 1e-9, 0.0, 1e-6);
}

TEST_CASE("a super-quadric half-bowl run follows the full run of a mirror-symmetric bed", "[half][superquadric][physics]") {
  // The full run solves each mirrored pair from its own warm start: the two answers agree to the
  // search's tolerance (superquadric.tolerance on the overlap, so about its square root on the
  // normal), not to rounding, and the torques and spins differ by that much. 10 nm and 0.1 mrad
  // after 3000 steps (a handful of crossings and seam contacts), torque and tallies to 1e-6.
  check_mirrored(run_mirrored({"particles.shape=superquadric", "time.settle_s=0.03"}, 3000, 30, 110), 1e-8, 1e-4, 1e-6);
}

TEST_CASE("a super-quadric half-bowl run follows the mirrored full run as the blade passes the seam", "[half][superquadric][physics]") {
  // The blade starts 5 degrees before the seam and passes it at about step 830, with the bed
  // over it: the half bowl must follow the mirrored full bowl through the passage as it does
  // elsewhere, the search's tolerance growing through the flow's chaos, with no
  // jump where the blade crosses. (No blade contact itself crosses the seam in this scene: the
  // next test carries one across.)
  const MirrorRun r = run_mirrored({"particles.shape=superquadric", "time.settle_s=0.03", "blade.initial_angle_rad=2.9287"},
                                   1500, 30, 110);
  check_mirrored(r, 1e-7, 1e-4, 1e-5);
}

TEST_CASE("a blade contact carried across the seam goes on as the mirror particle's does", "[half][superquadric][physics]") {
  // A blocky particle riding on the blade's top, moving with it, while the blade passes the seam
  // (the bed is a thin layer below the top, so nothing else reaches the rider). In the half bowl
  // it crosses with its blade contact held; from then on its contact must be the full run's
  // mirror particle's: the image triangle, and the same normal and spring in the blade frame.
  const SuperQuadric shape{0.00075, 0.0006, 0.00045, 4.0};
  // (The blade starts at 2.985 rad and turns 0.02 revolution in the warm-up: 1.8 degrees before
  // the seam; the rider crosses at about step 500.)
  const double along_m = 0.00453, across_m = -0.0001;  // on the top, behind the centre line
  std::int64_t rider = -1;
  const auto place_rider = [&](const Case& c, State& base) {
    const double angle = base.blade.angle_rad;
    const Quat q(Eigen::AngleAxisd(angle, Vec3::UnitZ()));
    const Vec3 x = q * Vec3(along_m, across_m, c.blade.floor_clearance_m + c.blade.height_m + shape.c_m);
    REQUIRE(x.y() > 0.0);
    auto& P = base.particles;
    std::size_t kept = 0;  // bed particles within reach of the rider make room
    for (std::size_t p = 0; p < P.size(); ++p) {
      if ((P.x_m[p] - x).norm() < P.radius_m[p] + superquadric_bounding_radius_m(shape) + 1e-4) continue;
      if (kept != p) P.copy_row(kept, p);
      P.id[kept] = static_cast<std::int64_t>(kept);
      ++kept;
    }
    P.resize(kept);
    add_superquadric(base, shape, x, q, c.particles.density_kg_m3);
    const double omega = c.blade_omega_rad_s();
    P.v_m_s.back() = (omega - swirl_rad_s) * Vec3::UnitZ().cross(x);  // the blade's velocity, after the swirl
    P.omega_rad_s.back() = omega * Vec3::UnitZ();
    rider = P.id.back();
  };
  struct Slot {
    std::int32_t triangle;
    Vec3 normal, xi_m;
  };
  const auto blade_slots = [](const State& s, std::int64_t id) {
    std::vector<Slot> out;
    const WallHistory& W = s.wall_history;
    for (std::size_t k = 0; k < W.size(); ++k)
      if (W.particle_id[k] == id && W.wall[k] == static_cast<std::int32_t>(WallKind::blade))
        out.push_back(Slot{W.triangle[k], W.normal[k], W.xi_m[k]});
    return out;
  };
  int contact_steps = 0, crossings_in_contact = 0, mismatched = 0;
  double worst_normal = 0.0, worst_spring_m = 0.0, largest_spring_m = 0.0;
  bool was_mirror = false, had_contact = false;
  std::size_t m = 0;
  const auto observe = [&](int, State& full, Engine& ef, State& half, Engine& eh) {
    ef.store_histories();
    eh.store_histories();
    m = half.particles.size();
    const auto r = static_cast<std::size_t>(rider);
    const Vec3& xh = half.particles.x_m[r];
    const bool is_mirror = (xh - full.particles.x_m[r + m]).norm() < (xh - full.particles.x_m[r]).norm();
    const std::vector<Slot> h = blade_slots(half, rider);
    const std::vector<Slot> f = blade_slots(full, rider + (is_mirror ? static_cast<std::int64_t>(m) : 0));
    const bool contact = !h.empty();
    contact_steps += contact;
    crossings_in_contact += contact && had_contact && is_mirror != was_mirror;
    was_mirror = is_mirror;
    had_contact = contact;
    if (h.size() != f.size()) {
      ++mismatched;
      return;
    }
    for (const Slot& a : h) {
      const auto b = std::find_if(f.begin(), f.end(), [&](const Slot& s) { return s.triangle == a.triangle; });
      if (b == f.end()) {
        ++mismatched;
        continue;
      }
      worst_normal = std::max(worst_normal, (a.normal - b->normal).norm());
      worst_spring_m = std::max(worst_spring_m, (a.xi_m - b->xi_m).norm());
      largest_spring_m = std::max(largest_spring_m, b->xi_m.norm());
    }
  };
  const int steps = 1500;
  const MirrorRun run = run_mirrored({"particles.shape=superquadric", "particles.count=24", "time.settle_s=0.03",
                                      "blade.initial_angle_rad=2.985"},
                                     steps, 30, 110, place_rider, observe);
  INFO("rider " << rider << " of " << m << ": blade contact in " << contact_steps << " of " << steps
                << " steps, crossings with the contact held " << crossings_in_contact << ", mismatched steps "
                << mismatched << "; worst normal difference " << worst_normal << ", worst spring difference "
                << worst_spring_m << " m of " << largest_spring_m << " m");
  CHECK(crossings_in_contact == 1);
  CHECK(contact_steps > steps * 9 / 10);
  CHECK(mismatched == 0);
  CHECK(worst_normal < 1e-6);
  REQUIRE(largest_spring_m > 0.0);
  CHECK(worst_spring_m < 1e-3 * largest_spring_m);
  check_mirrored(run, 1e-7, 1e-4, 1e-5, 2);  // (the rider and one more: the thin bed has few)
}

namespace {
Run cli(const std::string& a) { return run_cli(a); }
std::string tiny() { return source_path("tests/cases/tiny.ini"); }
}  // namespace

TEST_CASE("half bowl on the command line: same bits for any threads and split, conversions", "[run][half][cli]") {
  const std::string h0 = scratch("half-000.h5");
  Run r = cli("init " + tiny() + " --set bowl.symmetry=half -o " + h0 + " --quiet --force");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const State s0 = read_checkpoint(h0);
  CHECK(s0.particles.size() == 40);  // (80 + 1) / 2
  for (const Vec3& x : s0.particles.x_m) CHECK(x.y() >= 0.0);

  const std::string a = scratch("half-a.h5"), b = scratch("half-b.h5"), c1 = scratch("half-c1.h5"),
                    c = scratch("half-c.h5");
  REQUIRE(cli("step " + h0 + " -o " + a + " --threads 1 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + h0 + " -o " + b + " --threads 2 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + h0 + " -o " + c1 + " --until 0.37 --threads 2 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + c1 + " -o " + c + " --threads 1 --quiet --force").exit_code == 0);
  CHECK(state_content_hash(read_checkpoint(a)) == state_content_hash(read_checkpoint(b)));
  CHECK(state_content_hash(read_checkpoint(a)) == state_content_hash(read_checkpoint(c)));
  // The half bowl's wear against a full bowl's: step 0 of the half bowl without its contact
  // histories, and the same bed with its mirror images added, as a full bowl (no history either).
  // Both run one window through the command line. The full run knows nothing of the seam; it
  // must give each triangle the half bowl's wear, and (by the physics alone, not by a doubled
  // tally) its image the same wear. Images are found here by brute force on the centroids.
  State hz = read_checkpoint(h0);
  hz.pair_history = PairHistory{};
  hz.wall_history = WallHistory{};
  for (std::size_t p = 0; p < hz.particles.size(); ++p) {
    hz.particles.force_N[p].setZero();
    hz.particles.torque_N_m[p].setZero();
  }
  State fz = mirror_full(hz, 0.0);
  Case full_case = parse_case_text(hz.case_text, "half-000");
  full_case.bowl.symmetry = "full";
  fz.case_text = case_to_ini(full_case);
  const std::string hz0 = scratch("half-nohist.h5"), fz0 = scratch("mirrored-full.h5");
  write_checkpoint(hz0, hz, true);
  write_checkpoint(fz0, fz, true);
  REQUIRE(cli("step " + hz0 + " -o " + scratch("half-nohist-1.h5") + " --threads 1 --quiet --force").exit_code == 0);
  r = cli("step " + fz0 + " -o " + scratch("mirrored-full-1.h5") + " --threads 1 --quiet --force");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const State wh = read_checkpoint(scratch("half-nohist-1.h5")), wf = read_checkpoint(scratch("mirrored-full-1.h5"));
  const auto& F = wf.blade.F;
  const auto& V0 = wf.blade.V_original_m;
  auto centroid = [&](Eigen::Index t) { return Vec3((V0.row(F(t, 0)) + V0.row(F(t, 1)) + V0.row(F(t, 2))).transpose() / 3.0); };
  double deepest = 0.0, half_vs_full = 0.0, full_vs_image = 0.0;
  int images = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const double d = wf.wear.last_depth_m[static_cast<std::size_t>(t)];
    deepest = std::max(deepest, d);
    half_vs_full = std::max(half_vs_full, std::abs(wh.wear.last_depth_m[static_cast<std::size_t>(t)] - d));
    const Vec3 target = half_turn(centroid(t));
    for (Eigen::Index u = 0; u < F.rows(); ++u)
      if ((centroid(u) - target).norm() < 1e-12) {
        full_vs_image = std::max(full_vs_image, std::abs(wf.wear.last_depth_m[static_cast<std::size_t>(u)] - d));
        ++images;
        break;
      }
  }
  INFO("deepest wear " << deepest << " m; half vs full " << half_vs_full << " m; full vs image " << full_vs_image << " m");
  REQUIRE(deepest > 0.0);
  CHECK(images == F.rows());
  CHECK(half_vs_full <= 1e-9 * deepest);
  CHECK(full_vs_image <= 1e-9 * deepest);
  CHECK(wh.wear.alpha_m_per_W == Approx(wf.wear.alpha_m_per_W).epsilon(1e-9));
  CHECK(wh.clock.torque_impulse_N_m_s == Approx(wf.clock.torque_impulse_N_m_s).epsilon(1e-9));

  // Conversions: a full bowl forks into a half; back, or mid-window, is refused by name.
  const std::string f0 = scratch("full-000.h5"), fh = scratch("full-to-half.h5");
  REQUIRE(cli("init " + tiny() + " -o " + f0 + " --quiet --force").exit_code == 0);
  r = cli("fork " + f0 + " -o " + fh + " --set bowl.symmetry=half --force");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("half bowl:") && Catch::Contains("of y < 0"));
  const State sh = read_checkpoint(fh), sf = read_checkpoint(f0);
  std::size_t upper = 0;
  for (const Vec3& x : sf.particles.x_m) upper += x.y() >= 0.0;
  CHECK(sh.particles.size() == upper);  // the half keeps every particle of y >= 0
  // No particle of the half overlaps another, or a mirror, more than the full bed's deepest.
  double deepest_full = 0.0, deepest_half = 0.0;
  const auto& X = sf.particles.x_m;
  for (std::size_t i = 0; i < X.size(); ++i)
    for (std::size_t j = i + 1; j < X.size(); ++j)
      deepest_full = std::max(deepest_full, sf.particles.radius_m[i] + sf.particles.radius_m[j] - (X[i] - X[j]).norm());
  const auto& Y = sh.particles.x_m;
  for (std::size_t i = 0; i < Y.size(); ++i)
    for (std::size_t j = i; j < Y.size(); ++j) {
      const double rs = sh.particles.radius_m[i] + sh.particles.radius_m[j];
      if (j > i) deepest_half = std::max(deepest_half, rs - (Y[i] - Y[j]).norm());
      deepest_half = std::max(deepest_half, rs - (Y[i] - half_turn(Y[j])).norm());
    }
  INFO("deepest overlap: full bed " << deepest_full << " m, half with mirrors " << deepest_half << " m");
  CHECK(deepest_half <= deepest_full);
  REQUIRE(cli("step " + fh + " -o " + scratch("full-to-half-1.h5") + " --quiet --force").exit_code == 0);
  r = cli("fork " + a + " -o " + scratch("back.h5") + " --set bowl.symmetry=full --force");
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.output, Catch::Contains("is a half bowl"));
  const std::string mid = scratch("full-mid.h5");
  REQUIRE(cli("step " + f0 + " -o " + mid + " --until 0.5 --quiet --force").exit_code == 0);
  r = cli("fork " + mid + " -o " + scratch("mid-half.h5") + " --set bowl.symmetry=half --force");
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.output, Catch::Contains("end of a window"));
}

TEST_CASE("super-quadric half bowl on the command line: same bits for any threads and split, fork", "[run][half][superquadric][cli]") {
  const std::string sq = " --set particles.shape=superquadric --set time.settle_s=0.03";
  const std::string h0 = scratch("sq-half-000.h5");
  Run r = cli("init " + tiny() + sq + " --set bowl.symmetry=half -o " + h0 + " --quiet --force");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const State s0 = read_checkpoint(h0);
  CHECK(s0.particles.size() == 40);
  CHECK(s0.particles.shape[0][3] != 2.0);  // super-quadrics
  for (const Vec3& x : s0.particles.x_m) CHECK(x.y() >= 0.0);
  // A window at 1 and 2 threads, and split at 37% with the thread count changed: the same bits.
  const std::string a = scratch("sq-half-a.h5"), b = scratch("sq-half-b.h5"), c1 = scratch("sq-half-c1.h5"),
                    c = scratch("sq-half-c.h5");
  REQUIRE(cli("step " + h0 + " -o " + a + " --threads 1 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + h0 + " -o " + b + " --threads 2 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + h0 + " -o " + c1 + " --until 0.37 --threads 2 --quiet --force").exit_code == 0);
  REQUIRE(cli("step " + c1 + " -o " + c + " --threads 1 --quiet --force").exit_code == 0);
  const State sa = read_checkpoint(a);
  CHECK(state_content_hash(sa) == state_content_hash(read_checkpoint(b)));
  CHECK(state_content_hash(sa) == state_content_hash(read_checkpoint(c)));
  // Contacts across the seam were stored with their warm starts, in both bodies' frames.
  const State mid = read_checkpoint(c1);
  std::size_t images = 0, frames[2] = {0, 0};
  for (std::size_t k = 0; k < mid.pair_history.size(); ++k) {
    if (!mid.pair_history.image[k]) continue;
    ++images;
    if (mid.pair_history.warm_start[k].squaredNorm() > 0.0) ++frames[mid.pair_history.warm_start_frame[k]];
  }
  INFO("image pairs at 37%: " << images << ", warm starts in a's frame " << frames[0] << ", in b's " << frames[1]);
  CHECK(images >= 1);
  CHECK(frames[0] + frames[1] >= 1);
  // A full super-quadric bowl forks into a half: no kept particle overlaps a mirror more deeply
  // (by the shapes) than the full bed's deepest pair, checked here by brute force over all pairs.
  const std::string f0 = scratch("sq-full-000.h5"), fh = scratch("sq-full-to-half.h5");
  REQUIRE(cli("init " + tiny() + sq + " -o " + f0 + " --quiet --force").exit_code == 0);
  r = cli("fork " + f0 + " -o " + fh + " --set bowl.symmetry=half --force");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const State sf = read_checkpoint(f0), sh = read_checkpoint(fh);
  const auto overlap = [](const ParticleArrays& P, std::size_t i, std::size_t j, bool image) {
    const Vec3 xj = image ? half_turn(P.x_m[j]) : P.x_m[j];
    const Quat qj = image ? Quat(0.0, 0.0, 0.0, 1.0) * particle_orientation(P, j) : particle_orientation(P, j);
    const ShapeContact ct =
        superquadric_pair_contact(particle_shape(P, i), P.x_m[i], particle_orientation(P, i), particle_shape(P, j), xj, qj);
    return ct.touching ? ct.overlap_m : 0.0;
  };
  double deepest_full = 0.0, deepest_half = 0.0;
  for (std::size_t i = 0; i < sf.particles.size(); ++i)
    for (std::size_t j = i + 1; j < sf.particles.size(); ++j) deepest_full = std::max(deepest_full, overlap(sf.particles, i, j, false));
  for (std::size_t i = 0; i < sh.particles.size(); ++i)
    for (std::size_t j = i; j < sh.particles.size(); ++j) {
      if (j > i) deepest_half = std::max(deepest_half, overlap(sh.particles, i, j, false));
      deepest_half = std::max(deepest_half, overlap(sh.particles, i, j, true));
    }
  INFO("deepest shape overlap: full bed " << deepest_full << " m, half with mirrors " << deepest_half << " m");
  CHECK(deepest_full > 0.0);
  CHECK(deepest_half <= deepest_full);
  REQUIRE(cli("step " + fh + " -o " + scratch("sq-full-to-half-1.h5") + " --quiet --force").exit_code == 0);
}
