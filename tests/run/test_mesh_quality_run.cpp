// Mesh improvement in the run (wear.min_triangle_quality, wear/blade_wear.hpp): a threshold the
// worn mesh stays above changes no bit; one it falls below improves the mesh after the erosion,
// with a valid mesh, the same feature edges, the erosion's mass balance, a consistent checkpoint,
// and `run` equal to single steps.
#include <catch2/catch.hpp>

#include "cli_fixture.hpp"
#include "wearstep/geometry/blade_mesh.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/wear/mesh_features.hpp"
#include "wearstep/wear/validate.hpp"
#include "wearstep/wear/wear_measures.hpp"

using namespace wearstep;
using namespace wearstep::test;

namespace {

std::string tiny() { return source_path("tests/cases/tiny.ini"); }

}  // namespace

TEST_CASE("a quality threshold the worn mesh stays above changes no bit of the run", "[run][wear][improve]") {
  REQUIRE(run_cli("init " + tiny() + " -o " + scratch("q-off0.h5") + " --set wear.min_triangle_quality=0 --quiet")
              .exit_code == 0);
  REQUIRE(run_cli("init " + tiny() + " -o " + scratch("q-low0.h5") + " --set wear.min_triangle_quality=0.05 --quiet")
              .exit_code == 0);
  REQUIRE(run_cli("step " + scratch("q-off0.h5") + " -o " + scratch("q-off1.h5") + " --quiet").exit_code == 0);
  const Run r = run_cli("step " + scratch("q-low0.h5") + " -o " + scratch("q-low1.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, !Catch::Matchers::Contains("mesh improvement"));
  const State a = read_checkpoint(scratch("q-off1.h5")), b = read_checkpoint(scratch("q-low1.h5"));
  REQUIRE(min_triangle_quality(b.blade.V_m, b.blade.F) > 0.05);
  CHECK(a.blade.V_m == b.blade.V_m);
  CHECK(a.blade.F == b.blade.F);
  CHECK(a.blade.V_original_m == b.blade.V_original_m);
  CHECK(a.particles.x_m == b.particles.x_m);
  CHECK(a.wall_history.triangle == b.wall_history.triangle);
  CHECK(a.wall_history.xi_m == b.wall_history.xi_m);
  CHECK(a.wear.vertex_depth_m == b.wear.vertex_depth_m);
  CHECK(a.wear.last_depth_m == b.wear.last_depth_m);
  CHECK(a.tally.shear_energy_J == b.tally.shear_energy_J);
}

TEST_CASE("a quality threshold above the worn mesh improves it after each erosion, run = steps", "[run][wear][improve]") {
  // 0.95 is above even the unworn blade's 0.866, so the improvement runs after every erosion;
  // it changes only where wear made the triangles unequal.
  const std::string set = " --set wear.min_triangle_quality=0.95";
  REQUIRE(run_cli("init " + tiny() + " -o " + scratch("q0.h5") + set + " --quiet").exit_code == 0);
  const Run r1 = run_cli("step " + scratch("q0.h5") + " -o " + scratch("q1.h5"));
  INFO(r1.output);
  REQUIRE(r1.exit_code == 0);
  CHECK_THAT(r1.output, Catch::Matchers::Contains("mesh improvement"));
  REQUIRE(run_cli("step " + scratch("q1.h5") + " -o " + scratch("q2.h5") + " --quiet").exit_code == 0);
  const Run lifespan = run_cli("run " + scratch("q0.h5") + " --steps 2 --dir " + scratch("q-run") + " --quiet");
  INFO(lifespan.output);
  REQUIRE(lifespan.exit_code == 0);
  CHECK(state_content_hash(read_checkpoint(scratch("q-run/step-002.h5"))) ==
        state_content_hash(read_checkpoint(scratch("q2.h5"))));

  const State s2 = read_checkpoint(scratch("q2.h5"));
  const Case c = parse_case_text(s2.case_text, "q2");
  const TriangleMesh unworn = build_blade_mesh(c.blade_length_m(), c.blade.thickness_m, c.blade.height_m,
                                               c.blade.floor_clearance_m, c.blade.edge_length_m);
  // Something was improved: edges flipped (F differs from the unworn blade's).
  CHECK(s2.blade.F != unworn.F);
  CHECK(validate_mesh(s2.blade.V_m, s2.blade.F).ok);
  // The original surface keeps its feature edges and vertex kinds.
  const MeshFeatures f0 = detect_features(unworn.V_m, unworn.F), f2 = detect_features(s2.blade.V_original_m, s2.blade.F);
  CHECK(f2.feature_edges == f0.feature_edges);
  CHECK(f2.kind == f0.kind);
  // The original surface is the unworn box (its volume), the stored depths are the distances to
  // it, and each erosion's mass balance closes.
  CHECK(mesh_volume_m3(s2.blade.V_original_m, s2.blade.F) ==
        Approx(mesh_volume_m3(unworn.V_m, unworn.F)).epsilon(1e-12));
  const std::vector<double> depth = vertex_wear_depth(s2.blade.V_m, s2.blade.V_original_m, s2.blade.F);
  for (std::size_t v = 0; v < depth.size(); ++v) REQUIRE(std::abs(depth[v] - s2.wear.vertex_depth_m[v]) <= 1e-15);
  REQUIRE(s2.wear.window.size() == 2);
  for (std::size_t k = 0; k < 2; ++k)
    CHECK(std::abs(s2.wear.volume_lost_m3[k] / s2.wear.expected_loss_m3[k] - 1.0) <= c.wear.mass_balance_tolerance);
  // Every blade contact names a triangle of the mesh.
  for (std::size_t h = 0; h < s2.wall_history.size(); ++h)
    CHECK(s2.wall_history.triangle[h] < static_cast<std::int32_t>(s2.blade.F.rows()));
  // inspect shows the quality and what the improvement changed.
  const Run ins = run_cli("inspect " + scratch("q2.h5"));
  INFO(ins.output);
  CHECK_THAT(ins.output, Catch::Matchers::Contains("smallest quality") &&
                             Catch::Matchers::Contains("triangles re-connected by edge flips"));
}
