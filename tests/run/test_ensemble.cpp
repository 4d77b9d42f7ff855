// Ensembles of one wear window through the command line: flow + erode against step, pooling of
// members' tallies, the lineage, inspect's between-member error, and the refusals of erode.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "cli_fixture.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/run/advance.hpp"
#include "wearstep/run/pool_members.hpp"

namespace fs = std::filesystem;
using namespace wearstep;
using namespace wearstep::test;
using Catch::Matchers::Contains;

namespace {

std::string tiny() { return source_path("tests/cases/tiny.ini"); }
std::string e(const std::string& name) { return scratch("ens-" + name); }

void ok(const std::string& args) {
  const Run r = run_cli(args + " --quiet");
  INFO(args << "\n" << r.output);
  REQUIRE(r.exit_code == 0);
}

// Step 0 of the tiny case and its plain step 1, once per test process.
void make_start() {
  static bool done = false;
  if (done) return;
  ok("init " + tiny() + " -o " + e("s0.h5"));
  ok("step " + e("s0.h5") + " -o " + e("s1.h5"));
  done = true;
}

// Members k = 1..n of the window that starts at `start`: fork --seed k, then flow.
std::vector<std::string> members_of(const std::string& start, const std::string& tag, int n, const std::string& sets = "") {
  std::vector<std::string> out;
  for (int k = 1; k <= n; ++k) {
    const std::string f = e(tag + "-fork" + std::to_string(k) + ".h5"), m = e(tag + "-m" + std::to_string(k) + ".h5");
    if (!fs::exists(m)) {
      ok("fork " + start + " -o " + f + " --seed " + std::to_string(k) + sets);
      ok("flow " + f + " -o " + m);
    }
    out.push_back(m);
  }
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(line);
  return out;
}

std::string hash_of(const std::string& path) { return state_content_hash(read_checkpoint(path)); }

// A refusal: exit 1, one line that names the odd file and says why, and no output written.
void refused(const std::string& args, const std::string& odd, const std::string& why) {
  const std::string out = e("never.h5");
  const Run r = run_cli(args + " -o " + out + " --quiet");
  INFO(args << "\n" << r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Contains(odd) && Contains(why));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(out));
}

}  // namespace

TEST_CASE("flow then erode of one member writes the bits of step, in one piece or split", "[run][ensemble]") {
  make_start();
  ok("flow " + e("s0.h5") + " -o " + e("flow1.h5"));
  const State s1 = read_checkpoint(e("s1.h5")), m = read_checkpoint(e("flow1.h5"));
  // The member ends the window with its tally and the blade not yet eroded.
  CHECK(m.clock.windows_done == 1);
  CHECK(m.clock.window_steps_done == m.clock.window_steps_total);
  CHECK(erosion_pending(m));
  CHECK(m.wear.window.empty());
  CHECK(m.blade.V_m == read_checkpoint(e("s0.h5")).blade.V_m);
  CHECK(m.tally.shear_energy_J == s1.tally.shear_energy_J);
  CHECK(m.particles.x_m == s1.particles.x_m);
  CHECK(m.provenance.window_start_key == window_start_key(read_checkpoint(e("s0.h5"))));
  ok("erode " + e("flow1.h5") + " -o " + e("erode1.h5"));
  const State e1 = read_checkpoint(e("erode1.h5"));
  CHECK(state_content_hash(e1) == state_content_hash(s1));
  CHECK(e1.blade.V_m == s1.blade.V_m);
  CHECK(e1.wear.last_depth_m == s1.wear.last_depth_m);
  CHECK(e1.tally.members == 0);
  CHECK(e1.provenance.parent_hash == state_content_hash(m));
  // A flow split by --until, then erode, lands on the same bits.
  ok("flow " + e("s0.h5") + " -o " + e("flow-half.h5") + " --until 0.5");
  ok("flow " + e("flow-half.h5") + " -o " + e("flow-rest.h5"));
  CHECK(hash_of(e("flow-rest.h5")) == state_content_hash(m));
  CHECK(read_checkpoint(e("flow-rest.h5")).provenance.window_start_key == m.provenance.window_start_key);
  // And the next window too: flow + erode from the eroded state is the second step.
  ok("step " + e("s1.h5") + " -o " + e("s2.h5"));
  ok("flow " + e("erode1.h5") + " -o " + e("flow2.h5"));
  ok("erode " + e("flow2.h5") + " -o " + e("erode2.h5"));
  CHECK(hash_of(e("erode2.h5")) == hash_of(e("s2.h5")));
  // step and flow refuse a member (step would skip its erosion), naming it and what to do.
  for (const std::string sub : {"step", "flow"}) {
    const Run r = run_cli(sub + " " + e("flow1.h5") + " -o " + e("never.h5") + " --quiet");
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Contains("flow1.h5") && Contains("wearstep erode"));
    CHECK_FALSE(fs::exists(e("never.h5")));
  }
}

TEST_CASE("erode pools the members' tallies, calibrates alpha on the pool, and records every member", "[run][ensemble]") {
  make_start();
  const auto m = members_of(e("s0.h5"), "pool", 2);
  ok("erode " + m[0] + " " + m[1] + " -o " + e("pooled.h5") + " --threads 2");
  const State a = read_checkpoint(m[0]), b = read_checkpoint(m[1]), p = read_checkpoint(e("pooled.h5"));
  REQUIRE(a.tally.shear_energy_J != b.tally.shear_energy_J);  // the seeds made distinct samples
  const std::size_t n = p.tally.shear_energy_J.size();
  CHECK(p.tally.members == 2);
  CHECK(p.tally.blocks_done == a.tally.blocks_done + b.tally.blocks_done);
  double hottest_W = 0.0;
  const double window_s = a.clock.dt_s * static_cast<double>(a.clock.window_steps_total);
  for (std::size_t f = 0; f < n; ++f) {
    const double ea = a.tally.shear_energy_J[f], eb = b.tally.shear_energy_J[f];
    REQUIRE(p.tally.shear_energy_J[f] == ea + eb);
    // Rounding is relative to the energies, not to their difference (Welford's update).
    REQUIRE(p.tally.member_shear_m2_J2[f] == Approx((ea - eb) * (ea - eb) / 2.0).margin(1e-12 * (ea + eb) * (ea + eb)));
    REQUIRE(p.tally.contact_steps[f] == a.tally.contact_steps[f] + b.tally.contact_steps[f]);
    hottest_W = std::max(hottest_W, (ea + eb) / (2.0 * window_s));
    // Two members: the between-member error is |a - b| / (a + b).
    if (ea + eb > 0.0)
      REQUIRE(shear_power_relative_error_between_members(p.tally, f) == Approx(std::abs(ea - eb) / (ea + eb)).margin(1e-12));
  }
  CHECK(p.clock.blade_energy_J == a.clock.blade_energy_J + b.clock.blade_energy_J);
  // alpha from the pooled mean power over the members' summed duration; W_E = alpha S_E.
  const Case c = parse_case_text(p.case_text, "pooled");
  CHECK(p.wear.alpha_calibrated == 1);
  CHECK(p.wear.alpha_m_per_W == Approx(c.wear.target_depth_m / hottest_W).epsilon(1e-12));
  for (std::size_t f = 0; f < n; ++f)
    REQUIRE(p.wear.last_depth_m[f] ==
            Approx(p.wear.alpha_m_per_W * p.tally.shear_energy_J[f] / (2.0 * window_s)).epsilon(1e-12).margin(1e-300));
  CHECK(p.wear.blade_power_W.back() == Approx(p.clock.blade_energy_J / (2.0 * window_s)).epsilon(1e-12));
  // The first member's particles carry on.
  CHECK(p.particles.x_m == a.particles.x_m);
  CHECK(p.pair_history.xi_m == a.pair_history.xi_m);
  // Lineage: every ancestor once, the first member (the parent) last; the members listed.
  const auto chain = lines_of(p.provenance.lineage);
  REQUIRE(!chain.empty());
  CHECK(p.provenance.parent_hash == state_content_hash(a));
  CHECK_THAT(chain.back(), Catch::Matchers::StartsWith(state_content_hash(a) + " wearstep flow"));
  for (const std::string& h : {hash_of(e("s0.h5")), hash_of(e("pool-fork1.h5")), hash_of(e("pool-fork2.h5")),
                               state_content_hash(a), state_content_hash(b)}) {
    INFO(h << " in\n" << p.provenance.lineage);
    CHECK(std::count_if(chain.begin(), chain.end(), [&](const std::string& l) { return l.rfind(h + " ", 0) == 0; }) == 1);
  }
  const auto members = lines_of(p.provenance.members);
  REQUIRE(members.size() == 2);
  CHECK_THAT(members[0], Catch::Matchers::StartsWith(state_content_hash(a)));
  CHECK_THAT(members[1], Catch::Matchers::StartsWith(state_content_hash(b)));
  // The same members give the same bits on one thread; in the other order, the other particles.
  ok("erode " + m[0] + " " + m[1] + " -o " + e("pooled-t1.h5") + " --threads 1");
  CHECK(hash_of(e("pooled-t1.h5")) == state_content_hash(p));
  ok("erode " + m[1] + " " + m[0] + " -o " + e("pooled-ba.h5"));
  const State ba = read_checkpoint(e("pooled-ba.h5"));
  CHECK(ba.particles.x_m == b.particles.x_m);
  CHECK(ba.wear.alpha_m_per_W == Approx(p.wear.alpha_m_per_W).epsilon(1e-12));
  // inspect: the between-member error beside the block estimate, and the members.
  const Run j = run_cli("inspect " + e("pooled.h5") + " --json");
  INFO(j.output);
  REQUIRE(j.exit_code == 0);
  CHECK_THAT(j.output, Contains("\"members\": 2") && Contains("\"relative_error_between_members\": 0.") &&
                           Contains("\"median_relative_error_between_members\": 0.") &&
                           Contains("\"members\": [{\"content_hash\": \"" + state_content_hash(a)));
  const Run t = run_cli("inspect " + e("pooled.h5"));
  CHECK_THAT(t.output, Contains("between the 2 members") && Contains("pool 2 members"));
  // A step's inspect has no between-member error.
  const Run one = run_cli("inspect " + e("s1.h5") + " --json");
  CHECK_THAT(one.output, Contains("\"median_relative_error_between_members\": null"));
}

TEST_CASE("flow members forked with another wear setting still pool, and erode under that setting", "[run][ensemble]") {
  make_start();
  const auto m = members_of(e("s0.h5"), "pool", 2);
  const std::string sets = " --set wear.law=per_area --set wear.smoothing_length_m=0.001";
  ok("fork " + m[0] + " -o " + e("law-m1.h5") + sets);
  ok("fork " + m[1] + " -o " + e("law-m2.h5") + sets);
  ok("erode " + e("law-m1.h5") + " " + e("law-m2.h5") + " -o " + e("law-pooled.h5"));
  ok("erode " + m[0] + " " + m[1] + " -o " + e("law-plain.h5"));
  const State p = read_checkpoint(e("law-pooled.h5")), plain = read_checkpoint(e("law-plain.h5"));
  // The same pooled tally, eroded under the per-area law with smoothing instead of the paper's.
  CHECK(p.tally.shear_energy_J == plain.tally.shear_energy_J);
  CHECK(p.tally.members == 2);
  CHECK(p.wear.alpha_m3_per_W > 0.0);
  CHECK(p.wear.alpha_m_per_W == 0.0);
  CHECK(plain.wear.alpha_m_per_W > 0.0);
  CHECK(p.wear.last_depth_m != plain.wear.last_depth_m);
  // A fork with a seed of the window's start is another member; a member of another start is not.
  refused("erode " + e("law-m1.h5") + " " + m[1], e("pool-m2.h5"), "case");
}

TEST_CASE("members with a shorter window pool into one window of their summed duration", "[run][ensemble]") {
  make_start();
  const auto m = members_of(e("s0.h5"), "short", 2, " --set time.window_revolutions=0.02");
  ok("erode " + m[0] + " " + m[1] + " -o " + e("short.h5"));
  const State a = read_checkpoint(m[0]), p = read_checkpoint(e("short.h5")), s1 = read_checkpoint(e("s1.h5"));
  CHECK(a.clock.window_steps_total * 2 == s1.clock.window_steps_total);
  CHECK(p.tally.members == 2);
  const double member_s = a.clock.dt_s * static_cast<double>(a.clock.window_steps_total);
  CHECK(p.wear.blade_power_W.back() == Approx(p.clock.blade_energy_J / (2.0 * member_s)).epsilon(1e-12));
  CHECK(p.wear.window.size() == 1);
}

TEST_CASE("erode refuses members of different parents or windows, damaged, repeated or eroded ones", "[run][ensemble][errors]") {
  make_start();
  const auto m = members_of(e("s0.h5"), "pool", 2);
  SECTION("different parents: the same window of two lifespans") {
    // Step 1 of a fork of step 0 is another checkpoint at the same window and time.
    ok("fork " + e("s0.h5") + " -o " + e("other0.h5") + " --seed 9");
    ok("step " + e("other0.h5") + " -o " + e("other1.h5"));
    const auto here = members_of(e("s1.h5"), "here", 1), there = members_of(e("other1.h5"), "there", 1);
    refused("erode " + here[0] + " " + there[0], "there-m1.h5", "started from another checkpoint");
  }
  SECTION("different windows") {
    const auto next = members_of(e("s1.h5"), "next", 1);
    refused("erode " + m[0] + " " + next[0], "next-m1.h5", "a different window");
  }
  SECTION("a different window length or case") {
    const auto shorter = members_of(e("s0.h5"), "short", 1, " --set time.window_revolutions=0.02");
    refused("erode " + m[0] + " " + shorter[0], "short-m1.h5", "time.window_revolutions = 0.02 against 0.04");
  }
  SECTION("a damaged member") {
    const std::string cut = e("damaged.h5");
    fs::copy_file(m[1], cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, fs::file_size(cut) / 2);
    refused("erode " + m[0] + " " + cut, "damaged.h5", "truncated");
  }
  SECTION("the same member twice, or a fork of it") {
    refused("erode " + m[0] + " " + m[0], "pool-m1.h5", "the same state");
    ok("fork " + m[0] + " -o " + e("copy.h5") + " --seed 5");
    refused("erode " + m[0] + " " + e("copy.h5"), "copy.h5", "its tally is another member's");
  }
  SECTION("an eroded checkpoint or a window in progress") {
    refused("erode " + e("s1.h5"), "s1.h5", "not a flow member");
    ok("flow " + e("s0.h5") + " -o " + e("part.h5") + " --until 0.5");
    refused("erode " + m[0] + " " + e("part.h5"), "part.h5", "window is 50% done");
  }
}
