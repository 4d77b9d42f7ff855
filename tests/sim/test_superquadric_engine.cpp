// Super-quadric particles in the time loop: resting on the floor, equivalence with the sphere
// path at m = 2, the rotational time-step limit, and (through the command line) restart and
// thread-count invariance, the detection counters and the failure threshold.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "cli_fixture.hpp"
#include "fixtures.hpp"

#include "wearstep/core/error.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/shape/superquadric.hpp"
#include "wearstep/sim/diagnostics.hpp"
#include "wearstep/sim/engine.hpp"
#include "wearstep/sim/init.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/sim/time_step.hpp"

using namespace wearstep;
using namespace wearstep::test;

namespace {

void add_superquadric(State& s, const SuperQuadric& sq, const Vec3& x, const Quat& q, double density_kg_m3) {
  auto& P = s.particles;
  const std::size_t i = P.size();
  P.resize(i + 1);
  P.id[i] = static_cast<std::int64_t>(i);
  P.radius_m[i] = superquadric_bounding_radius_m(sq);
  P.mass_kg[i] = density_kg_m3 * superquadric_volume_m3(sq);
  P.inertia_kg_m2[i] = superquadric_principal_inertia_kg_m2(sq, density_kg_m3);
  P.shape[i] = Vec4(sq.a_m, sq.b_m, sq.c_m, sq.m);
  P.orientation[i] = Vec4(q.w(), q.x(), q.y(), q.z());
  P.x_m[i] = x;
}

double rel_diff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, (a[i] - b[i]).norm());
    scale = std::max(scale, a[i].norm());
  }
  return scale > 0.0 ? worst / scale : worst;
}

}  // namespace

TEST_CASE("a flat super-quadric dropped on the floor comes to rest lying flat at height c", "[superquadric][engine]") {
  // c/a = 0.5, blockiness 4, dropped tilted by 0.6 rad from 2 mm; settled after about 1.2 s.
  const SuperQuadric sq{0.75e-3, 0.6e-3, 0.375e-3, 4.0};
  const double density = 2500.0;
  const ContactParameters law = make_contact_law(2000.0, 2.0 / 7.0, 0.5, 0.4, 1.0);
  State s;
  const Quat tilt(Eigen::AngleAxisd(0.6, Vec3(1.0, 1.0, 0.3).normalized()));
  add_superquadric(s, sq, Vec3(0.0, 0.0, 2e-3), tilt, density);
  const double m = s.particles.mass_kg[0];
  const double t_c = pi * std::sqrt(m / law.k_n_N_per_m);
  Scene sc = floor_scene(law, t_c / 20.0);
  sc.gravity_m_s2 = Vec3(0.0, 0.0, -9.81);
  sc.superquadric = true;
  Engine engine(sc, s);
  const auto steps = static_cast<long>(std::ceil((std::getenv("WEARSTEP_DEBUG_FLAT") ? 3.0 : 1.5) / sc.dt_s));
  for (long i = 0; i < steps; ++i) {
    engine.time_step(0.0);
    if (std::getenv("WEARSTEP_DEBUG_FLAT") && i % 20000 == 0)
      std::printf("t %.3f z %.6e v %.3e w %.3e tilt %.3e\n", i * sc.dt_s, s.particles.x_m[0].z(), s.particles.v_m_s[0].norm(),
                  s.particles.omega_rad_s[0].norm(), 1.0 - std::abs((particle_orientation(s.particles, 0) * Vec3::UnitZ()).z()));
  }
  const auto& P = s.particles;
  // At rest: the static compression m g / k_n is 1.3e-8 m, far inside the tolerance.
  CHECK(P.v_m_s[0].norm() < 1e-5);
  // It may keep spinning about the vertical: a point contact has no torsional friction.
  const Vec3 w = P.omega_rad_s[0];
  CHECK(Vec3(w.x(), w.y(), 0.0).norm() < 1e-2);
  CHECK(std::abs(P.x_m[0].z() - sq.c_m) < 1e-3 * sq.c_m);
  // Lying flat: the body's short (z) axis is vertical.
  const Vec3 axis = particle_orientation(P, 0) * Vec3::UnitZ();
  CHECK(std::abs(axis.z()) > 1.0 - 1e-6);
  // The orientation stayed a unit quaternion.
  CHECK(std::abs(P.orientation[0].norm() - 1.0) < 1e-12);
}

TEST_CASE("m = 2 super-quadrics with a = b = c reproduce the sphere engine", "[superquadric][engine]") {
  // The tiny case's step 0 (spheres in a bowl, blade turning), advanced by both paths.
  const Case c = read_case_file(source_path("tests/cases/tiny.ini"));
  InitReport report;
  State a = initialize_state(c, case_to_ini(c), nullptr, report);
  State b = a;
  const Scene sa = make_scene(c, a, report.dt_s);
  Scene sb = sa;
  sb.superquadric = true;
  sb.blade_adjacency = std::make_shared<MeshAdjacency>(build_mesh_adjacency(b.blade.V_m, b.blade.F));
  Engine ea(sa, a), eb(sb, b);
  const double omega = sa.blade_omega_rad_s, angle0 = a.blade.angle_rad;
  std::vector<Vec3> f_first_a, f_first_b;
  for (int i = 1; i <= 1000; ++i) {
    const double angle = angle0 + omega * sa.dt_s * i;
    ea.time_step(angle);
    eb.time_step(angle);
    if (i == 1) {
      f_first_a = a.particles.force_N;
      f_first_b = b.particles.force_N;
    }
  }
  INFO("pair " << ea.counters().pair_contacts << " wall " << ea.counters().wall_contacts << " blade "
                << ea.counters().blade_contacts);
  REQUIRE(ea.counters().pair_contacts > 500);  // the comparison covers many contacts of each kind
  REQUIRE(ea.counters().wall_contacts > 1000);
  CHECK(ea.counters().pair_contacts == eb.counters().pair_contacts);
  CHECK(ea.counters().wall_contacts == eb.counters().wall_contacts);
  CHECK(ea.counters().blade_contacts == eb.counters().blade_contacts);
  // After one step, every particle's force agrees to 1e-9 of itself. Allowed on top: a contact
  // that grazes at onset (overlap below 1e-10 r) may be seen by one path and not the other; its
  // force is then at most k_n 1e-10 r (seen once here: 3.8e-11 N on a 5e-3 N particle force).
  const double onset_N = sa.particle_law.k_n_N_per_m * 1e-10 * 0.5 * c.particles.d_min_m;
  int worse = 0;
  for (std::size_t p = 0; p < f_first_a.size(); ++p)
    if (!((f_first_a[p] - f_first_b[p]).norm() <= 1e-9 * f_first_a[p].norm() + onset_N)) ++worse;
  CHECK(worse == 0);
  // After 1000 steps the two runs have drifted apart only by that seed difference.
  CHECK(rel_diff(a.particles.force_N, b.particles.force_N) < 1e-7);
  CHECK(rel_diff(a.particles.torque_N_m, b.particles.torque_N_m) < 1e-7);
  CHECK(rel_diff(a.particles.v_m_s, b.particles.v_m_s) < 1e-7);
  CHECK(rel_diff(a.particles.omega_rad_s, b.particles.omega_rad_s) < 1e-7);
  CHECK(rel_diff(a.particles.x_m, b.particles.x_m) < 1e-9);
  double shear_a = 0.0, shear_b = 0.0, diff = 0.0;
  for (std::size_t f = 0; f < a.tally.shear_energy_J.size(); ++f) {
    shear_a += a.tally.shear_energy_J[f];
    shear_b += b.tally.shear_energy_J[f];
    diff = std::max(diff, std::abs(a.tally.shear_energy_J[f] - b.tally.shear_energy_J[f]));
  }
  if (ea.counters().blade_contacts > 0) {
    CHECK(shear_a > 0.0);
    CHECK(diff <= 1e-7 * shear_a);
  }
  CHECK(eb.counters().shape.evaluated > 0);
  CHECK(eb.counters().shape.failures == 0);
}

TEST_CASE("the time step limit accounts for the rotation of elongated super-quadrics", "[superquadric][time]") {
  const std::string tiny = source_path("tests/cases/tiny.ini");
  const Case spheres = read_case_file(tiny);
  const std::vector<std::string> sq = {"particles.shape=superquadric", "particles.aspect_b_min=0.3",
                                       "particles.aspect_c_min=0.3", "particles.blockiness_max=8"};
  const TimeStepInfo ts = derive_time_step(spheres);
  const TimeStepInfo tq = derive_time_step(read_case_file(tiny, sq));
  CHECK(ts.rotation_limit_s == 0.0);
  REQUIRE(tq.rotation_limit_s > 0.0);
  CHECK(tq.rotation_factor > 1.0);
  CHECK(tq.rotation_limit_s < ts.stability_limit_s);
  CHECK(tq.stability_limit_s == tq.rotation_limit_s);
  // The default rule stays inside the limit; a forced step between the two limits is fine for
  // spheres and refused for super-quadrics, with the reason.
  CHECK(tq.dt_s < tq.stability_limit_s);
  const std::string dt = "time.dt_s=" + std::to_string(0.5 * (tq.rotation_limit_s + ts.stability_limit_s));
  CHECK_NOTHROW(derive_time_step(read_case_file(tiny, {dt})));
  std::vector<std::string> forced = sq;
  forced.push_back(dt);
  CHECK_THROWS_WITH(derive_time_step(read_case_file(tiny, forced)), Catch::Matchers::Contains("rotation"));
}

namespace {

std::string sq_step0() {
  static const std::string path = [] {
    const std::string out = scratch("sq-step-000.h5");
    const Run r = run_cli("init " + source_path("tests/cases/tiny.ini") + " -o " + out +
                          " --set particles.shape=superquadric --quiet");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return out;
  }();
  return path;
}

}  // namespace

TEST_CASE("super-quadric runs: same bits for any thread count and any split, counters in inspect", "[run][superquadric]") {
  const State s0 = read_checkpoint(sq_step0());
  // Shapes drawn from the case's ranges, turned at random.
  double m_lo = 1e9, m_hi = 0.0, turned = 0.0;
  for (std::size_t i = 0; i < s0.particles.size(); ++i) {
    m_lo = std::min(m_lo, s0.particles.shape[i][3]);
    m_hi = std::max(m_hi, s0.particles.shape[i][3]);
    turned = std::max(turned, 1.0 - std::abs(s0.particles.orientation[i][0]));
  }
  CHECK(m_lo >= 2.5);
  CHECK(m_hi <= 6.0);
  CHECK(m_hi - m_lo > 1.0);
  CHECK(turned > 0.1);

  REQUIRE(run_cli("step " + sq_step0() + " -o " + scratch("sq-t1.h5") + " --threads 1 --quiet").exit_code == 0);
  REQUIRE(run_cli("step " + sq_step0() + " -o " + scratch("sq-t2.h5") + " --threads 2 --quiet").exit_code == 0);
  REQUIRE(run_cli("step " + sq_step0() + " -o " + scratch("sq-half.h5") + " --until 0.5 --threads 2 --quiet").exit_code == 0);
  REQUIRE(run_cli("step " + scratch("sq-half.h5") + " -o " + scratch("sq-rest.h5") + " --threads 1 --quiet").exit_code == 0);
  const State t1 = read_checkpoint(scratch("sq-t1.h5")), t2 = read_checkpoint(scratch("sq-t2.h5"));
  const State rest = read_checkpoint(scratch("sq-rest.h5"));
  CHECK(state_content_hash(t1) == state_content_hash(t2));
  CHECK(state_content_hash(t1) == state_content_hash(rest));
  CHECK(t1.particles.orientation == rest.particles.orientation);
  CHECK(t1.pair_history.warm_start == rest.pair_history.warm_start);
  CHECK(t1.pair_history.warm_start_frame == rest.pair_history.warm_start_frame);
  CHECK(t1.pair_history.warm_start_step == rest.pair_history.warm_start_step);
  // Touching pairs carry the last change of their warm start (the next search starts from it).
  CHECK(std::count_if(t1.pair_history.warm_start_step.begin(), t1.pair_history.warm_start_step.end(),
                      [](const Vec3& w) { return w != Vec3::Zero(); }) > 0);
  CHECK(t1.contact_stats.evaluated == rest.contact_stats.evaluated);
  // The particles turned during the window, and contact detection was busy and healthy.
  CHECK(t1.particles.orientation != s0.particles.orientation);
  CHECK(t1.contact_stats.evaluated > 1000);
  CHECK(t1.contact_stats.failures == 0);
  double shear = 0.0;
  for (double e : t1.tally.shear_energy_J) shear += e;
  CHECK(shear > 0.0);

  const Run text = run_cli("inspect " + scratch("sq-t1.h5"));
  CHECK_THAT(text.output, Catch::Matchers::Contains("shape contacts") && Catch::Matchers::Contains("Newton iterations"));
  const Run json = run_cli("inspect " + scratch("sq-t1.h5") + " --json");
  CHECK_THAT(json.output, Catch::Matchers::Contains("\"evaluated\": " + std::to_string(t1.contact_stats.evaluated)));
}

TEST_CASE("init with a bounding-sphere settle gives the same bits with 1 or 2 threads", "[run][superquadric][init]") {
  // Tiny case, super-quadrics, the first 0.03 of its 0.04 s settle as bounding spheres: both the
  // proxy path and the super-quadric path of init, then the warm-up.
  const std::string base = "init " + source_path("tests/cases/tiny.ini") +
                           " --set particles.shape=superquadric --set time.proxy_settle_s=0.03 --quiet --force";
  const Run one = run_cli(base + " -o " + scratch("sq-proxy-t1.h5") + " --threads 1");
  const Run two = run_cli(base + " -o " + scratch("sq-proxy-t2.h5") + " --threads 2");
  INFO(one.output << two.output);
  REQUIRE(one.exit_code == 0);
  REQUIRE(two.exit_code == 0);
  CHECK_THAT(one.output, Catch::Matchers::Contains("with bounding spheres"));  // the proxy settle ran
  const State a = read_checkpoint(scratch("sq-proxy-t1.h5")), b = read_checkpoint(scratch("sq-proxy-t2.h5"));
  CHECK(a.provenance.threads == 1);
  CHECK(b.provenance.threads == 2);
  CHECK(state_content_hash(a) == state_content_hash(b));
  CHECK(a.particles.x_m == b.particles.x_m);
  CHECK(a.particles.orientation == b.particles.orientation);
  CHECK(a.pair_history.warm_start == b.pair_history.warm_start);
  CHECK(a.pair_history.warm_start_frame == b.pair_history.warm_start_frame);
  CHECK(a.particles.shape[0][3] != 2.0);  // super-quadrics, not spheres
  // The comparison sees a different state: another seed.
  REQUIRE(run_cli(base + " -o " + scratch("sq-proxy-seed2.h5") + " --threads 1 --set init.seed=2").exit_code == 0);
  CHECK(state_content_hash(read_checkpoint(scratch("sq-proxy-seed2.h5"))) != state_content_hash(a));
}

TEST_CASE("too many failed super-quadric contact searches stop the step without a checkpoint", "[run][superquadric]") {
  // One Newton iteration and one polytope iteration cannot meet the tightest tolerance the case
  // allows (1e-15 of the smallest half-extent) in every search, and with a threshold of zero any
  // failure stops the step.
  const std::string forked = scratch("sq-crippled.h5");
  const Run f = run_cli("fork " + sq_step0() + " -o " + forked +
                        " --set superquadric.max_iterations=1 --set superquadric.fallback_max_iterations=1"
                        " --set superquadric.tolerance=1e-15"
                        " --set superquadric.max_failure_rate=0");
  INFO(f.output);
  REQUIRE(f.exit_code == 0);
  const std::string out = scratch("sq-crippled-1.h5");
  const Run r = run_cli("step " + forked + " -o " + out + " --quiet");
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.output, Catch::Matchers::Contains("super-quadric contact detection failed") &&
                           Catch::Matchers::Contains("superquadric.max_failure_rate"));
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST_CASE("a settle begun with bounding spheres ends near the bed of a super-quadric settle", "[superquadric][init]") {
  // The tiny case with super-quadrics settled 0.15 s: all as super-quadrics (A), the first 0.1 s
  // as bounding spheres (B), or all of it as bounding spheres (C, the state at the swap).
  Case c = read_case_file(source_path("tests/cases/tiny.ini"),
                          {"particles.shape=superquadric", "time.settle_s=0.15", "time.warmup_revolutions=0"});
  InitReport ra, rb, rc;
  const State a = initialize_state(c, case_to_ini(c), nullptr, ra);
  c.time.proxy_settle_s = 0.1;
  const State b = initialize_state(c, case_to_ini(c), nullptr, rb);
  c.time.proxy_settle_s = 0.15;
  const State sc = initialize_state(c, case_to_ini(c), nullptr, rc);
  CHECK(ra.proxy_settle_steps == 0);
  CHECK(rb.proxy_settle_steps == static_cast<std::int64_t>(std::ceil(0.1 / rb.dt_s)));
  CHECK(rc.proxy_settle_steps == rc.settle_steps);
  CHECK(rb.settle_steps == ra.settle_steps);
  // The bed: the proxy bed is looser before the swap and compacts in the remaining 0.05 s; it
  // ends within 15% of the super-quadric bed's height. Measured +9% with the first blade mesh
  // and -5% with the half-turn-symmetric one (other diagonals on four faces): the 80-particle
  // bed's height moves by that much with any small change, so the bound is two-sided.
  INFO("bed height: super-quadric " << ra.bed_height_m << " m, proxy then super-quadric " << rb.bed_height_m
                                    << " m, proxy only " << rc.bed_height_m << " m");
  CHECK(rb.bed_height_m / ra.bed_height_m < 1.15);
  CHECK(rb.bed_height_m / ra.bed_height_m > 0.85);
  // The swap makes no overlap deeper than the bounding spheres' (each shape lies inside its
  // sphere), brute force over all pairs of C; and it is small against the thinnest half-axis.
  const auto& P = sc.particles;
  double sphere_overlap = 0.0, c_min = 1e9;
  for (std::size_t i = 0; i < P.size(); ++i) {
    c_min = std::min(c_min, P.shape[i].head<3>().minCoeff());
    for (std::size_t j = i + 1; j < P.size(); ++j)
      sphere_overlap = std::max(sphere_overlap, P.radius_m[i] + P.radius_m[j] - (P.x_m[i] - P.x_m[j]).norm());
  }
  const Overlaps o = largest_overlaps(c, sc);
  INFO("at the swap: largest super-quadric overlap " << o.particle_m << " m, bounding spheres " << sphere_overlap << " m");
  CHECK(o.particle_m <= sphere_overlap * (1.0 + 1e-6) + 1e-12);
  CHECK(o.particle_m < 0.02 * c_min);

  // Refused when longer than the settle itself, naming both keys.
  try {
    (void)read_case_file(source_path("tests/cases/tiny.ini"), {"time.settle_s=0.08", "time.proxy_settle_s=0.1"});
    FAIL("a proxy settle longer than the settle was accepted");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("time.proxy_settle_s") && Catch::Matchers::Contains("time.settle_s"));
  }
}
