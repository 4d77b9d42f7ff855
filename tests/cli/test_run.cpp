// End-to-end runs of the tiny case through the command line: determinism across thread counts,
// restart equivalence, and clear refusals of bad inputs.
#include <hdf5.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_fixture.hpp"

#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/sim/init.hpp"
#include "wearstep/sim/window.hpp"

namespace fs = std::filesystem;
using namespace wearstep;

using namespace wearstep::test;

namespace {

Run run(const std::string& args) { return run_cli(args); }

std::string tiny_case() { return source_path("tests/cases/tiny.ini"); }

// Step 0 of the tiny case, made once per test process.
std::string step0() {
  static const std::string path = [] {
    const std::string out = scratch("step-000.h5");
    const Run r = run("init " + tiny_case() + " -o " + out + " --quiet");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return out;
  }();
  return path;
}

std::string p(const std::string& name) { return scratch(name); }

}  // namespace

TEST_CASE("a step tallies blade contacts and records its parent", "[run]") {
  const Run r = run("step " + step0() + " -o " + p("tally.h5") + " --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const State s0 = read_checkpoint(step0());
  const State s1 = read_checkpoint(p("tally.h5"));
  CHECK(s1.clock.windows_done == 1);
  CHECK(s1.clock.window_steps_done == s1.clock.window_steps_total);
  CHECK(s1.provenance.parent_hash == state_content_hash(s0));
  double shear = 0.0;
  std::int64_t contacts = 0;
  for (std::size_t f = 0; f < s1.tally.shear_energy_J.size(); ++f) {
    shear += s1.tally.shear_energy_J[f];
    contacts += s1.tally.contact_steps[f];
  }
  CHECK(contacts > 0);  // the window really touched the blade, so the comparisons below mean something
  CHECK(shear > 0.0);
  // The blade turned by exactly window_revolutions.
  const Case c = parse_case_text(s1.case_text, "tally");
  CHECK(s1.blade.angle_rad - s0.blade.angle_rad == Approx(2 * 3.14159265358979323846 * c.time.window_revolutions).epsilon(1e-12));
  // The input is untouched, and an existing output is not overwritten without --force.
  CHECK(state_content_hash(read_checkpoint(step0())) == state_content_hash(s0));
  const Run again = run("step " + step0() + " -o " + p("tally.h5") + " --quiet");
  CHECK(again.exit_code != 0);
  CHECK_THAT(again.output, Catch::Matchers::Contains("--force"));
}

TEST_CASE("the same checkpoint gives the same bits with 1 or 2 threads", "[run]") {
  const Run a = run("step " + step0() + " -o " + p("t1.h5") + " --threads 1 --quiet");
  const Run b = run("step " + step0() + " -o " + p("t2.h5") + " --threads 2 --quiet");
  REQUIRE(a.exit_code == 0);
  REQUIRE(b.exit_code == 0);
  const State s1 = read_checkpoint(p("t1.h5")), s2 = read_checkpoint(p("t2.h5"));
  CHECK(s1.provenance.threads == 1);
  CHECK(s2.provenance.threads == 2);
  CHECK(state_content_hash(s1) == state_content_hash(s2));
  CHECK(s1.particles.x_m == s2.particles.x_m);
  CHECK(s1.tally.shear_energy_J == s2.tally.shear_energy_J);
  // More threads than cores: the engine cuts the particles into one range per thread, with more
  // pairs across ranges; the sums stay the same.
  for (const int t : {3, 5}) {
    const std::string out = p("t" + std::to_string(t) + ".h5");
    REQUIRE(run("step " + step0() + " -o " + out + " --threads " + std::to_string(t) + " --quiet").exit_code == 0);
    CHECK(state_content_hash(read_checkpoint(out)) == state_content_hash(s1));
  }
}

TEST_CASE("init gives the same bits with 1 or 2 threads", "[run]") {
  REQUIRE(run("init " + tiny_case() + " -o " + p("init-t1.h5") + " --threads 1 --quiet").exit_code == 0);
  REQUIRE(run("init " + tiny_case() + " -o " + p("init-t2.h5") + " --threads 2 --quiet").exit_code == 0);
  CHECK(state_content_hash(read_checkpoint(p("init-t1.h5"))) == state_content_hash(read_checkpoint(p("init-t2.h5"))));
}

TEST_CASE("step --until 0.5 then step gives the same bits as one step", "[run]") {
  REQUIRE(run("step " + step0() + " -o " + p("whole.h5") + " --quiet").exit_code == 0);
  REQUIRE(run("step " + step0() + " -o " + p("half.h5") + " --until 0.5 --quiet").exit_code == 0);
  const State half = read_checkpoint(p("half.h5"));
  CHECK(half.clock.windows_done == 0);
  CHECK(half.clock.window_steps_done == (half.clock.window_steps_total + 1) / 2);
  const Run rest = run("step " + p("half.h5") + " -o " + p("rest.h5") + " --quiet --threads 1");
  INFO(rest.output);
  REQUIRE(rest.exit_code == 0);
  const State whole = read_checkpoint(p("whole.h5")), joined = read_checkpoint(p("rest.h5"));
  CHECK(joined.clock.windows_done == 1);
  CHECK(state_content_hash(whole) == state_content_hash(joined));
  CHECK(whole.particles.v_m_s == joined.particles.v_m_s);
  CHECK(whole.pair_history.xi_m == joined.pair_history.xi_m);
  CHECK(whole.tally.shear_energy_J == joined.tally.shear_energy_J);
  CHECK(whole.series.torque_N_m == joined.series.torque_N_m);
  // And a window continues into the next one the same way: two steps in a row versus a split.
  REQUIRE(run("step " + p("whole.h5") + " -o " + p("two.h5") + " --quiet").exit_code == 0);
  REQUIRE(run("step " + p("rest.h5") + " -o " + p("two-split-a.h5") + " --until 0.3 --quiet").exit_code == 0);
  REQUIRE(run("step " + p("two-split-a.h5") + " -o " + p("two-split-b.h5") + " --quiet").exit_code == 0);
  CHECK(state_content_hash(read_checkpoint(p("two.h5"))) == state_content_hash(read_checkpoint(p("two-split-b.h5"))));
}

TEST_CASE("bad inputs are refused with a clear message and a non-zero exit", "[run][errors]") {
  SECTION("unknown key") {
    const std::string bad = p("typo.ini");
    std::ifstream in(tiny_case());
    std::ofstream out(bad);
    out << in.rdbuf() << "\n[blade]\nhieght_m = 0.007\n";
    out.close();
    const Run r = run("init " + bad + " -o " + p("never.h5") + " --quiet");
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("hieght_m") && Catch::Matchers::Contains("typo.ini"));
    CHECK_FALSE(fs::exists(p("never.h5")));
  }
  SECTION("negative clearance") {
    const Run r = run("init " + tiny_case() + " -o " + p("never.h5") + " --set blade.floor_clearance_m=-0.0001 --quiet");
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("blade.floor_clearance_m") && Catch::Matchers::Contains("> 0"));
  }
  SECTION("particles larger than the bowl") {
    const Run r = run("init " + tiny_case() + " -o " + p("never.h5") +
                      " --set particles.d_min_m=0.02 --set particles.d_max_m=0.02 --quiet");
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("particles.d_max_m"));
  }
  SECTION("time step above the stability limit") {
    const Run r = run("init " + tiny_case() + " -o " + p("never.h5") + " --set time.dt_s=1e-4 --quiet");
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("stability limit"));
  }
  SECTION("truncated checkpoint") {
    const std::string cut = p("truncated.h5");
    fs::copy_file(step0(), cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, fs::file_size(cut) / 2);
    const Run r = run("step " + cut + " -o " + p("never.h5") + " --quiet");
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("truncated.h5"));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);  // one line, no HDF5 error stack
    CHECK_FALSE(fs::exists(p("never.h5")));
  }
  SECTION("newer schema version") {
    const std::string newer = p("newer.h5");
    fs::copy_file(step0(), newer, fs::copy_options::overwrite_existing);
    const hid_t f = H5Fopen(newer.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    const hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    REQUIRE(a >= 0);
    const std::int32_t v = checkpoint_format_version + 1;
    REQUIRE(H5Awrite(a, H5T_NATIVE_INT32, &v) >= 0);
    H5Aclose(a);
    H5Fclose(f);
    const Run r = run("inspect " + newer);
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("newer.h5") && Catch::Matchers::Contains("version"));
  }
  SECTION("not a checkpoint") {
    const Run r = run("inspect " + tiny_case());
    CHECK(r.exit_code != 0);
    CHECK_THAT(r.output, Catch::Matchers::Contains("tiny.ini"));
  }
}

TEST_CASE("inspect reports the state in text and JSON", "[run]") {
  REQUIRE(run("step " + step0() + " -o " + p("inspected.h5") + " --quiet --force").exit_code == 0);
  const Run t = run("inspect " + p("inspected.h5"));
  REQUIRE(t.exit_code == 0);
  CHECK_THAT(t.output, Catch::Matchers::Contains("bed height") && Catch::Matchers::Contains("hottest"));
  const Run j = run("inspect " + p("inspected.h5") + " --json");
  REQUIRE(j.exit_code == 0);
  const State s = read_checkpoint(p("inspected.h5"));
  CHECK_THAT(j.output, Catch::Matchers::Contains("\"content_hash\": \"" + state_content_hash(s) + "\""));
  CHECK_THAT(j.output, Catch::Matchers::Contains("\"particles\": " + std::to_string(s.particles.size())));
}

TEST_CASE("every subcommand takes the common options --threads N and --quiet", "[run][cli]") {
  const std::string d = p("common/");
  const std::string common1 = " --threads 1 --quiet", common2 = " --threads 2 --quiet";
  const Run init = run("init " + tiny_case() + " -o " + d + "s0.h5" + common1);
  INFO(init.output);
  REQUIRE(init.exit_code == 0);
  CHECK(init.output.find("case tiny:") == std::string::npos);  // quiet: no case summary
  CHECK(read_checkpoint(d + "s0.h5").provenance.threads == 1);
  REQUIRE(run("step " + d + "s0.h5 -o " + d + "s1.h5 --until 0.2" + common2).exit_code == 0);
  CHECK(read_checkpoint(d + "s1.h5").provenance.threads == 2);
  REQUIRE(run("run " + d + "s0.h5 --steps 1 --dir " + d + "run" + common1).exit_code == 0);
  CHECK(fs::exists(d + "run/step-001.h5"));
  // fork: the same state as its parent, written on the given threads.
  REQUIRE(run("fork " + d + "s0.h5 -o " + d + "fork.h5" + common2).exit_code == 0);
  const State forked = read_checkpoint(d + "fork.h5");
  CHECK(forked.provenance.threads == 2);
  CHECK(state_content_hash(forked) == state_content_hash(read_checkpoint(d + "s0.h5")));
  // The read-only commands answer as without the options.
  const Run inspect_plain = run("inspect " + d + "s0.h5"), inspect = run("inspect " + d + "s0.h5" + common1);
  CHECK(inspect.exit_code == 0);
  CHECK(inspect.output == inspect_plain.output);
  const Run diff = run("diff " + d + "s0.h5 " + d + "fork.h5" + common2);
  CHECK(diff.exit_code == 0);
  CHECK_THAT(diff.output, Catch::Matchers::StartsWith("equal"));
  REQUIRE(run("export " + d + "s0.h5 -o " + d + "vtk" + common1).exit_code == 0);
  CHECK(fs::exists(d + "vtk/s0-blade.vtp"));
  REQUIRE(run("flow " + d + "s0.h5 -o " + d + "m1.h5" + common2).exit_code == 0);
  CHECK(read_checkpoint(d + "m1.h5").provenance.threads == 2);
  REQUIRE(run("erode " + d + "m1.h5 -o " + d + "e1.h5" + common1).exit_code == 0);
  CHECK(read_checkpoint(d + "e1.h5").provenance.threads == 1);
  // A negative thread count is refused by every one of them, naming the value.
  for (const std::string& cmd : {"init " + tiny_case() + " -o " + d + "never.h5", "step " + d + "s0.h5 -o " + d + "never.h5",
                                 "run " + d + "s0.h5 --steps 1 --dir " + d + "never", "fork " + d + "s0.h5 -o " + d + "never.h5",
                                 "inspect " + d + "s0.h5", "diff " + d + "s0.h5 " + d + "s0.h5",
                                 "export " + d + "s0.h5 -o " + d + "never",
                                 "flow " + d + "s0.h5 -o " + d + "never.h5", "erode " + d + "m1.h5 -o " + d + "never.h5"}) {
    const Run bad = run(cmd + " --threads -1 --quiet");
    INFO(cmd << ": " << bad.output);
    CHECK(bad.exit_code == 2);
    CHECK_THAT(bad.output, Catch::Matchers::Contains("--threads -1"));
  }
  CHECK_FALSE(fs::exists(d + "never.h5"));
  CHECK_FALSE(fs::exists(d + "never"));
}

TEST_CASE("progress: each phase is reported once before its first step, then up to its total", "[progress]") {
  // The printer starts its clock at the report of no steps done, so rate and ETA count the whole
  // phase (a clock started at the first report after some steps overstated the rate).
  const Case c = read_case_file(tiny_case(), {"time.warmup_revolutions=0.01", "time.settle_s=0.01"});
  std::vector<Progress> seen;
  const ProgressFn record = [&](const Progress& p) { seen.push_back(p); };
  InitReport report;
  State s = initialize_state(c, case_to_ini(c), record, report);
  WindowOptions o;
  o.until_fraction = 0.01;
  o.progress = record;
  o.progress_every = 50;
  run_window(c, s, o);
  std::vector<std::string> phases;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const bool first_of_phase = i == 0 || std::string(seen[i].phase) != seen[i - 1].phase;
    INFO("report " << i << ": " << seen[i].phase << " " << seen[i].steps_done << "/" << seen[i].steps_total);
    if (first_of_phase) {
      phases.emplace_back(seen[i].phase);
      CHECK(seen[i].steps_done == 0);
    } else {
      CHECK(seen[i].steps_done > seen[i - 1].steps_done);
    }
    const bool last_of_phase = i + 1 == seen.size() || std::string(seen[i + 1].phase) != seen[i].phase;
    if (last_of_phase) CHECK(seen[i].steps_done == seen[i].steps_total);
  }
  CHECK(std::find(phases.begin(), phases.end(), "settle") != phases.end());
  CHECK(std::find(phases.begin(), phases.end(), "warm-up") != phases.end());
  CHECK(phases.back() == "window");
}
