// Case files: the shipped cases parse to the paper's values, the resolved text round-trips
// bit for bit, and every refusal names the key, where it came from and what is allowed.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "wearstep/core/error.hpp"
#include "wearstep/io/case.hpp"

using Catch::Matchers::Contains;
using wearstep::Case;
using wearstep::CaseError;

namespace {

std::string case_path(const std::string& name) {
  return std::string(WEARSTEP_SOURCE_DIR) + "/cases/" + name + ".ini";
}

// Only the required keys, the mini case's values.
const std::string kMinimal = R"(
[case]
name = unit
[bowl]
diameter_m = 0.04
[blade]
height_m = 0.007
thickness_m = 0.002
floor_clearance_m = 0.0001
wall_clearance_m = 0.0001
edge_length_m = 0.0005
rpm = 100
[particles]
count = 1800
d_min_m = 0.00145
d_max_m = 0.00155
density_kg_m3 = 2500
[contact]
k_n_N_per_m = 2000
kt_over_kn = 0.2857142857142857
restitution = 0.9
friction = 0.4
wall_restitution = 0.9
wall_friction = 0.4
)";

// kMinimal with one line replaced (or removed, when `to` is empty).
std::string edited(const std::string& from, const std::string& to) {
  std::string text = kMinimal;
  const auto at = text.find(from + "\n");
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size() + 1, to.empty() ? std::string{} : to + "\n");
  return text;
}

// The message of the CaseError that `f` throws; fails the test if it throws none.
std::string case_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const CaseError& e) {
    return e.what();
  }
  FAIL("expected a CaseError");
  return {};
}

std::string error_for(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return case_error([&] { wearstep::parse_case_text(text, "cases/unit.ini", overrides); });
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Every field of Case except `source`, which names where the text came from.
void require_identical(const Case& a, const Case& b) {
  CHECK(a.name == b.name);
  CHECK(same_bits(a.bowl.diameter_m, b.bowl.diameter_m));
  CHECK(same_bits(a.blade.height_m, b.blade.height_m));
  CHECK(same_bits(a.blade.thickness_m, b.blade.thickness_m));
  CHECK(same_bits(a.blade.floor_clearance_m, b.blade.floor_clearance_m));
  CHECK(same_bits(a.blade.wall_clearance_m, b.blade.wall_clearance_m));
  CHECK(same_bits(a.blade.edge_length_m, b.blade.edge_length_m));
  CHECK(same_bits(a.blade.rpm, b.blade.rpm));
  CHECK(same_bits(a.blade.initial_angle_rad, b.blade.initial_angle_rad));
  CHECK(a.particles.shape == b.particles.shape);
  CHECK(a.particles.count == b.particles.count);
  CHECK(same_bits(a.particles.d_min_m, b.particles.d_min_m));
  CHECK(same_bits(a.particles.d_max_m, b.particles.d_max_m));
  CHECK(same_bits(a.particles.density_kg_m3, b.particles.density_kg_m3));
  CHECK(same_bits(a.contact.k_n_N_per_m, b.contact.k_n_N_per_m));
  CHECK(same_bits(a.contact.kt_over_kn, b.contact.kt_over_kn));
  CHECK(same_bits(a.contact.restitution, b.contact.restitution));
  CHECK(same_bits(a.contact.friction, b.contact.friction));
  CHECK(same_bits(a.contact.wall_restitution, b.contact.wall_restitution));
  CHECK(same_bits(a.contact.wall_friction, b.contact.wall_friction));
  CHECK(same_bits(a.contact.tangential_damping, b.contact.tangential_damping));
  CHECK(same_bits(a.time.steps_per_collision, b.time.steps_per_collision));
  CHECK(same_bits(a.time.dt_s, b.time.dt_s));
  CHECK(same_bits(a.time.window_revolutions, b.time.window_revolutions));
  CHECK(same_bits(a.time.warmup_revolutions, b.time.warmup_revolutions));
  CHECK(same_bits(a.time.settle_s, b.time.settle_s));
  CHECK(a.init.seed == b.init.seed);
  CHECK(same_bits(a.gravity_m_s2, b.gravity_m_s2));
  CHECK(same_bits(a.skin_fraction, b.skin_fraction));
}

// Values shared by all four shipped cases (the paper's set-up and the documented choices).
void check_common(const Case& c) {
  CHECK(c.blade.height_m == 0.007);
  CHECK(c.blade.thickness_m == 0.002);
  CHECK(c.blade.edge_length_m == 0.0005);
  CHECK(c.blade.rpm == 100.0);
  CHECK(c.blade.initial_angle_rad == 0.0);
  // The paper's particle shapes (eq 4), whichever shape the case selects.
  CHECK(c.particles.blockiness_min == 2.5);
  CHECK(c.particles.blockiness_max == 6.0);
  CHECK(c.particles.aspect_b_min == 0.5);
  CHECK(c.particles.aspect_b_max == 1.0);
  CHECK(c.particles.aspect_c_min == 0.5);
  CHECK(c.particles.aspect_c_max == 1.0);
  CHECK(c.superquadric.max_failure_rate == 1e-3);
  CHECK(c.particles.density_kg_m3 == 2500.0);
  CHECK(c.contact.kt_over_kn == 2.0 / 7.0);
  CHECK(c.contact.restitution == 0.9);
  CHECK(c.contact.friction == 0.4);
  CHECK(c.contact.wall_restitution == 0.9);
  CHECK(c.contact.wall_friction == 0.4);
  CHECK(c.contact.tangential_damping == 1.0);
  // t_c/10 where the study vouches for it (mini, and mini-sq with super-quadrics), else t_c/20
  // (docs/speed-accuracy.md).
  CHECK(c.time.steps_per_collision == (c.name == "mini" || c.name == "mini-sq" ? 10.0 : 20.0));
  CHECK(c.time.dt_s == 0.0);
  CHECK(c.time.window_revolutions == 2.0);
  CHECK(c.time.warmup_revolutions == 0.5);
  CHECK(c.init.seed == 1u);
  CHECK(c.gravity_m_s2 == 9.81);
  CHECK(c.skin_fraction == 0.2);
}

}  // namespace

TEST_CASE("shipped case files parse to the paper's values", "[case]") {
  SECTION("base") {
    const Case c = wearstep::read_case_file(case_path("base"));
    check_common(c);
    CHECK(c.name == "base");
    CHECK(c.particles.shape == "superquadric");  // the paper's particles
    CHECK(c.source == case_path("base"));
    CHECK(c.bowl.diameter_m == 0.135);
    CHECK(c.blade.floor_clearance_m == 0.0001);
    CHECK(c.blade.wall_clearance_m == 0.0001);
    CHECK(c.particles.count == 914000);
    CHECK(c.particles.d_min_m == 0.00045);
    CHECK(c.particles.d_max_m == 0.00055);
    CHECK(c.contact.k_n_N_per_m == 1000.0);
    CHECK(c.time.settle_s == 0.2);
    CHECK(c.blade_length_m() == Approx(0.1348).epsilon(1e-12));
  }
  SECTION("case2") {
    const Case c = wearstep::read_case_file(case_path("case2"));
    check_common(c);
    CHECK(c.name == "case2");
    CHECK(c.particles.shape == "superquadric");  // the paper's particles
    CHECK(c.bowl.diameter_m == 0.135);
    CHECK(c.blade.floor_clearance_m == 0.0003);
    CHECK(c.blade.wall_clearance_m == 0.0003);
    CHECK(c.particles.count == 914000);
    CHECK(c.particles.d_min_m == 0.00045);
    CHECK(c.particles.d_max_m == 0.00055);
    CHECK(c.contact.k_n_N_per_m == 1000.0);
    CHECK(c.time.settle_s == 0.2);
  }
  SECTION("case3") {
    const Case c = wearstep::read_case_file(case_path("case3"));
    check_common(c);
    CHECK(c.name == "case3");
    CHECK(c.particles.shape == "superquadric");  // the paper's particles
    CHECK(c.bowl.diameter_m == 0.135);
    CHECK(c.blade.floor_clearance_m == 0.0001);
    CHECK(c.blade.wall_clearance_m == 0.0001);
    CHECK(c.particles.count == 62000);
    CHECK(c.particles.d_min_m == 0.00145);
    CHECK(c.particles.d_max_m == 0.00155);
    CHECK(c.contact.k_n_N_per_m == 2000.0);
    CHECK(c.time.settle_s == 0.3);
  }
  SECTION("mini") {
    const Case c = wearstep::read_case_file(case_path("mini"));
    check_common(c);
    CHECK(c.name == "mini");
    CHECK(c.particles.shape == "sphere");
    CHECK(c.bowl.diameter_m == 0.040);
    CHECK(c.blade.floor_clearance_m == 0.0001);
    CHECK(c.blade.wall_clearance_m == 0.0001);
    CHECK(c.particles.count == 4000);
    CHECK(c.particles.d_min_m == 0.00145);
    CHECK(c.particles.d_max_m == 0.00155);
    CHECK(c.contact.k_n_N_per_m == 2000.0);
    CHECK(c.time.settle_s == 0.3);
  }
  SECTION("mini-sq: the mini case with super-quadrics") {
    const Case c = wearstep::read_case_file(case_path("mini-sq"));
    check_common(c);
    CHECK(c.name == "mini-sq");
    CHECK(c.particles.shape == "superquadric");
    Case m = wearstep::read_case_file(case_path("mini"));
    m.name = c.name;
    m.source = c.source;
    m.particles.shape = c.particles.shape;
    // Nothing else differs: the same time step, wear settings and sizes.
    CHECK(wearstep::case_to_ini(m) == wearstep::case_to_ini(c));
  }
}

TEST_CASE("optional keys take the defaults of Case", "[case]") {
  const Case c = wearstep::parse_case_text(kMinimal, "cases/unit.ini");
  const Case defaults;
  CHECK(c.source == "cases/unit.ini");
  CHECK(c.particles.shape == defaults.particles.shape);
  CHECK(c.blade.initial_angle_rad == defaults.blade.initial_angle_rad);
  CHECK(c.contact.tangential_damping == defaults.contact.tangential_damping);
  CHECK(c.time.steps_per_collision == defaults.time.steps_per_collision);
  CHECK(c.time.dt_s == defaults.time.dt_s);
  CHECK(c.time.window_revolutions == defaults.time.window_revolutions);
  CHECK(c.time.warmup_revolutions == defaults.time.warmup_revolutions);
  CHECK(c.time.settle_s == defaults.time.settle_s);
  CHECK(c.init.seed == defaults.init.seed);
  CHECK(c.gravity_m_s2 == defaults.gravity_m_s2);
  CHECK(c.skin_fraction == defaults.skin_fraction);
}

TEST_CASE("case_to_ini then parse_case_text reproduces every field bit for bit", "[case]") {
  SECTION("awkward values") {
    Case c = wearstep::parse_case_text(kMinimal, "cases/unit.ini");
    c.name = "round trip: [x] = y";
    c.bowl.diameter_m = 0.1 + 0.2 - 0.25;  // 0.050000000000000044
    c.blade.height_m = 0.02 / 3.0;
    c.blade.thickness_m = std::nextafter(0.002, 1.0);
    c.blade.floor_clearance_m = 1e-4 / 3.0;
    c.blade.wall_clearance_m = std::nextafter(1e-4, 0.0);
    c.blade.edge_length_m = 4.9406564584124654e-4 * 1.0000000000000002;
    c.blade.rpm = 100.0 / 7.0;
    c.blade.initial_angle_rad = -0.0;
    c.particles.count = std::int64_t{9'000'000'000};
    c.particles.d_min_m = 1.45e-3 / 1.1;
    c.particles.d_max_m = 1.55e-3 * (1 + 1e-15);
    c.particles.density_kg_m3 = 2500.0 / 3.0;
    c.contact.k_n_N_per_m = 2e3 * 3.14159;
    c.contact.kt_over_kn = 2.0 / 7.0;
    c.contact.restitution = 0.9 * 0.9;
    c.contact.friction = 0.1 * 3.0;
    c.contact.wall_restitution = std::nextafter(1.0, 0.0);
    c.contact.wall_friction = 1e-300;
    c.contact.tangential_damping = 1.0 / 9.0;
    c.time.steps_per_collision = 20.0 + 1.0 / 3.0;
    c.time.dt_s = 1.234567890123456789e-6;
    c.time.window_revolutions = 1e300;
    c.time.warmup_revolutions = 0.0;
    c.time.settle_s = std::numeric_limits<double>::min();
    c.init.seed = std::numeric_limits<std::uint64_t>::max();
    c.gravity_m_s2 = 9.80665;
    c.skin_fraction = 2.0;

    const std::string text = wearstep::case_to_ini(c);
    const Case back = wearstep::parse_case_text(text, "checkpoint");
    CHECK(back.source == "checkpoint");
    require_identical(c, back);
    CHECK(wearstep::case_to_ini(back) == text);
  }
  SECTION("every shipped case") {
    for (const char* name : {"base", "case2", "case3", "mini"}) {
      INFO(name);
      const Case c = wearstep::read_case_file(case_path(name));
      require_identical(c, wearstep::parse_case_text(wearstep::case_to_ini(c), "checkpoint"));
    }
  }
}

TEST_CASE("resolved text lists every key under its section header", "[case]") {
  const std::string text = wearstep::case_to_ini(wearstep::read_case_file(case_path("mini")));
  for (const char* section : {"[case]", "[bowl]", "[blade]", "[particles]", "[contact]", "[time]",
                              "[init]", "[gravity]", "[neighbour]"}) {
    CHECK_THAT(text, Contains(std::string("\n") + section + "\n"));
  }
  CHECK_THAT(text, Contains("\ng_m_s2 = 9.81\n"));
  CHECK_THAT(text, Contains("\nskin_fraction = 0.2\n"));
  CHECK_THAT(text, Contains("\ncount = 4000\n"));
  CHECK_THAT(text, Contains("\nshape = sphere\n"));
}

TEST_CASE("case_to_ini refuses a name that cannot be read back", "[case]") {
  Case c = wearstep::parse_case_text(kMinimal, "cases/unit.ini");
  c.name = "a # b";
  CHECK_THAT(case_error([&] { wearstep::case_to_ini(c); }), Contains("case.name"));
}

TEST_CASE("schema help has one line per key", "[case]") {
  const std::string help = wearstep::case_schema_help();
  CHECK_THAT(help, Contains("bowl.diameter_m"));
  CHECK_THAT(help, Contains("inner bowl diameter"));
  CHECK_THAT(help, Contains("required"));
  CHECK_THAT(help, Contains("neighbour.skin_fraction"));
  CHECK_THAT(help, Contains("in (0, 2]"));
  CHECK_THAT(help, Contains("one of: sphere"));
  CHECK_THAT(help, Contains("wear.driver"));
  CHECK_THAT(help, Contains("superquadric.max_failure_rate"));
  // A header plus one line per key of the schema, counted as the resolved case file writes them.
  const std::string resolved = wearstep::case_to_ini(wearstep::read_case_file(WEARSTEP_SOURCE_DIR "/cases/mini.ini"));
  std::size_t keys = 0;
  for (std::size_t at = 0; (at = resolved.find("\n", at)) != std::string::npos; ++at)
    if (at + 1 < resolved.size() && resolved[at + 1] != '#' && resolved[at + 1] != '[' && resolved[at + 1] != '\n') ++keys;
  CHECK(keys > 45);
  CHECK(static_cast<std::size_t>(std::count(help.begin(), help.end(), '\n')) == keys + 1);
}

TEST_CASE("an unknown key is refused with file name and suggestion", "[case]") {
  const std::string msg = error_for(edited("height_m = 0.007", "hieght_m = 0.007"));
  CHECK_THAT(msg, Contains("cases/unit.ini"));
  CHECK_THAT(msg, Contains("unknown key 'blade.hieght_m'"));
  CHECK_THAT(msg, Contains("did you mean 'blade.height_m'?"));

  // A unit suffix left off, and a key in the wrong section.
  CHECK_THAT(error_for(kMinimal + "[gravity]\ng = 9.81\n"),
             Contains("did you mean 'gravity.g_m_s2'?"));
  CHECK_THAT(error_for(kMinimal + "[bowl]\nrpm = 100\n"), Contains("did you mean 'blade.rpm'?"));

  SECTION("read from a file, the message names the path") {
    const auto path = std::filesystem::temp_directory_path() / "wearstep_test_typo.ini";
    {
      std::ofstream out(path);
      out << edited("height_m = 0.007", "hieght_m = 0.007");
    }
    const std::string file_msg = case_error([&] { wearstep::read_case_file(path.string()); });
    std::filesystem::remove(path);
    CHECK_THAT(file_msg, Contains(path.string() + ": unknown key 'blade.hieght_m'"));
  }
}

TEST_CASE("a missing case file is refused", "[case]") {
  const std::string msg = case_error([] { wearstep::read_case_file(case_path("no_such_case")); });
  CHECK_THAT(msg, Contains("no_such_case.ini"));
}

TEST_CASE("a missing required key is refused with its description", "[case]") {
  const std::string msg = error_for(edited("diameter_m = 0.04", ""));
  CHECK_THAT(
      msg,
      Contains("cases/unit.ini: missing required key 'bowl.diameter_m' (inner bowl diameter, m)"));
}

TEST_CASE("a value out of range is refused with the allowed range", "[case]") {
  const std::string msg =
      error_for(edited("floor_clearance_m = 0.0001", "floor_clearance_m = -0.0001"));
  CHECK_THAT(
      msg,
      Contains(
          "cases/unit.ini: blade.floor_clearance_m = -0.0001 is out of range: must be > 0 (m)"));

  CHECK_THAT(error_for(edited("restitution = 0.9", "restitution = 1.5")),
             Contains("contact.restitution = 1.5 is out of range: must be in (0, 1]"));
  CHECK_THAT(error_for(kMinimal + "[time]\nsteps_per_collision = 4\n"),
             Contains("time.steps_per_collision = 4 is out of range: must be >= 5"));
  CHECK_THAT(error_for(edited("count = 1800", "count = 0")),
             Contains("particles.count = 0 is out of range: must be >= 1"));
  CHECK_THAT(error_for(kMinimal + "[neighbour]\nskin_fraction = 0\n"),
             Contains("must be in (0, 2]"));
  CHECK_THAT(
      error_for(kMinimal, {"contact.friction=-0.1"}),
      Contains(
          "--set contact.friction=-0.1: contact.friction = -0.1 is out of range: must be >= 0"));
}

TEST_CASE("values that are not numbers are refused naming key and text", "[case]") {
  CHECK_THAT(error_for(edited("diameter_m = 0.04", "diameter_m = 0.04m")),
             Contains("bowl.diameter_m = '0.04m' is not a number"));
  CHECK_THAT(error_for(edited("diameter_m = 0.04", "diameter_m = nan")),
             Contains("bowl.diameter_m = 'nan' is not a finite number"));
  CHECK_THAT(error_for(edited("count = 1800", "count = 1.8e3")),
             Contains("particles.count = '1.8e3' is not an integer"));
  CHECK_THAT(error_for(kMinimal + "[init]\nseed = -1\n"),
             Contains("init.seed = '-1' is not an integer"));
  CHECK_THAT(error_for(edited("rpm = 100", "rpm =")), Contains("blade.rpm = '' is not a number"));
  CHECK_THAT(error_for(edited("rpm = 100", "rpm = 1e400")),
             Contains("blade.rpm = '1e400' does not fit in a double"));
  CHECK_THAT(error_for(edited("count = 1800", "count = 99999999999999999999")),
             Contains("does not fit in a 64-bit integer"));
  // A leading '+' is read as a sign.
  CHECK(wearstep::parse_case_text(edited("rpm = 100", "rpm = +50"), "x").blade.rpm == 50.0);
}

TEST_CASE("a duplicate key is refused", "[case]") {
  const std::string msg = error_for(kMinimal + "[blade]\nrpm = 50\n");
  CHECK_THAT(msg, Contains("cases/unit.ini"));
  CHECK_THAT(msg, Contains("'blade.rpm' is given more than once"));
}

TEST_CASE("a line the parser cannot read is refused", "[case]") {
  CHECK_THAT(error_for(kMinimal + "[time]\nsettle_s 0.3\n"), Contains("cases/unit.ini"));
}

TEST_CASE("particles larger than the bowl are refused", "[case]") {
  const std::string msg = error_for(edited("d_max_m = 0.00155", "d_max_m = 0.05"));
  CHECK_THAT(msg, Contains("particles larger than the bowl"));
  CHECK_THAT(msg, Contains("d_max_m < bowl.diameter_m / 4 = 0.01 m"));
  CHECK_THAT(error_for(edited("d_max_m = 0.00155", "d_max_m = 0.011")),
             Contains("allowed: d_max_m < bowl.diameter_m / 4"));
}

TEST_CASE("d_min above d_max is refused", "[case]") {
  const std::string msg = error_for(edited("d_min_m = 0.00145", "d_min_m = 0.0016"));
  CHECK_THAT(msg, Contains("particles.d_min_m = 0.0016"));
  CHECK_THAT(msg, Contains("d_min_m <= d_max_m"));
}

TEST_CASE("a blade that does not fit the bowl is refused", "[case]") {
  CHECK_THAT(error_for(edited("wall_clearance_m = 0.0001", "wall_clearance_m = 0.02")),
             Contains("2 * wall_clearance_m < bowl.diameter_m"));
  CHECK_THAT(error_for(edited("thickness_m = 0.002", "thickness_m = 0.04")),
             Contains("thickness_m < bowl.diameter_m"));
  // 4 mm thick with a 0.1 mm gap in a 40 mm bowl: the box corners cross the wall.
  CHECK_THAT(error_for(edited("thickness_m = 0.002", "thickness_m = 0.004")),
             Contains("blade corners outside the bowl"));
}

TEST_CASE("particle shapes: sphere or superquadric, with ordered shape ranges", "[case]") {
  const std::string msg = error_for(kMinimal + "[particles]\nshape = cube\n");
  CHECK_THAT(msg, Contains("particles.shape = 'cube'"));
  CHECK_THAT(msg, Contains("allowed: sphere|superquadric") || Contains("one of: sphere, superquadric") ||
                      Contains("sphere"));
  CHECK_THAT(msg, Contains("super-quadrics"));
  const Case c = wearstep::parse_case_text(kMinimal + "[particles]\nshape = superquadric\n", "sq");
  CHECK(c.particles.superquadric());
  CHECK(c.particles.blockiness_min == 2.5);
  CHECK(c.particles.blockiness_max == 6.0);
  CHECK(c.particles.aspect_b_min == 0.5);
  CHECK_THAT(error_for(kMinimal + "[particles]\nshape = superquadric\nblockiness_min = 5\nblockiness_max = 3\n"),
             Contains("particles.blockiness_min = 5 is larger than particles.blockiness_max = 3"));
  CHECK_THAT(error_for(kMinimal + "[particles]\nshape = superquadric\nblockiness_min = 1.5\n"),
             Contains("particles.blockiness_min"));
  CHECK_THAT(error_for(kMinimal + "[superquadric]\nmax_failure_rate = 2\n"), Contains("superquadric.max_failure_rate"));
}

TEST_CASE("overrides apply after the file", "[case]") {
  const Case c = wearstep::read_case_file(
      case_path("mini"), {"particles.count=500", "time.dt_s = 1e-6", "case.name=mini-b"});
  CHECK(c.particles.count == 500);
  CHECK(c.time.dt_s == 1e-6);
  CHECK(c.name == "mini-b");
  CHECK(c.source == case_path("mini"));

  // An override can supply a key the file lacks.
  CHECK(wearstep::parse_case_text(edited("rpm = 100", ""), "x", {"blade.rpm=60"}).blade.rpm ==
        60.0);
}

TEST_CASE("an unknown override key is refused naming the override", "[case]") {
  const std::string msg = error_for(kMinimal, {"blade.hieght_m=0.008"});
  CHECK_THAT(msg, Contains("--set blade.hieght_m=0.008: unknown key 'blade.hieght_m'"));
  CHECK_THAT(msg, Contains("did you mean 'blade.height_m'?"));
}

TEST_CASE("a malformed override is refused", "[case]") {
  CHECK_THAT(error_for(kMinimal, {"blade.rpm"}), Contains("--set blade.rpm: malformed override"));
  CHECK_THAT(error_for(kMinimal, {"rpm=100"}), Contains("--set rpm=100: malformed override"));
  CHECK_THAT(error_for(kMinimal, {"=100"}), Contains("malformed override"));
  CHECK_THAT(error_for(kMinimal, {"blade.=100"}), Contains("malformed override"));
  CHECK_THAT(error_for(kMinimal, {"blade.rpm=50", "blade.rpm=60"}), Contains("more than once"));
}
