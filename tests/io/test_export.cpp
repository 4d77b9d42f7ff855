// export: the fields of the blade and particle meshes equal their definitions from the
// checkpoint in either frame; the command line exports a run folder, refuses to overwrite without
// --force and to mix two checkpoints of one name, and --check names a missing .h5. The files'
// readers (VTK, meshio, ParaView) are tested by tests/io/test_export_readers.py and
// tests/io/test_paraview.sh.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "cli_fixture.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/export.hpp"

using namespace wearstep;
using namespace wearstep::test;
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const ExportArray& field(const std::vector<ExportArray>& list, const std::string& name) {
  for (const ExportArray& a : list)
    if (a.name == name) return a;
  FAIL("no field " << name);
  throw;
}

// Computed here from the definitions, in another order than the exporter: equal to rounding.
bool close(double got, double expected) { return std::abs(got - expected) <= 1e-13 * std::abs(expected) + 1e-300; }

}  // namespace

TEST_CASE("export: mesh fields equal their definitions from the checkpoint, in the bowl and the blade frame", "[run][export]") {
  REQUIRE(run_cli("init " + source_path("tests/cases/tiny.ini") + " -o " + scratch("m0.h5") + " --quiet").exit_code == 0);
  REQUIRE(run_cli("step " + scratch("m0.h5") + " -o " + scratch("m05.h5") + " --until 0.5 --quiet").exit_code == 0);
  const State s = read_checkpoint(scratch("m05.h5"));
  const auto& V = s.blade.V_m;
  const auto& F = s.blade.F;
  const auto nf = static_cast<std::size_t>(F.rows()), nv = static_cast<std::size_t>(V.rows());
  const double T = s.clock.dt_s * static_cast<double>(s.clock.window_steps_done);
  REQUIRE(T > 0.0);
  const double c = std::cos(s.blade.angle_rad), sn = std::sin(s.blade.angle_rad);
  REQUIRE(std::abs(sn) > 0.05);  // a turned blade: the two frames differ

  const ExportMesh bowl = blade_export_mesh(s, ExportFrame::bowl);
  const ExportMesh own = blade_export_mesh(s, ExportFrame::blade);
  REQUIRE(bowl.point_count() == nv);
  REQUIRE(bowl.cell_count() == nf);
  int off = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    const auto i = static_cast<Eigen::Index>(v);
    const double expected[3] = {c * V(i, 0) - sn * V(i, 1), sn * V(i, 0) + c * V(i, 1), V(i, 2)};
    for (int k = 0; k < 3; ++k) {
      off += close(bowl.points_m[3 * v + k], expected[k]) ? 0 : 1;
      off += own.points_m[3 * v + k] == V(i, k) ? 0 : 1;
    }
  }
  CHECK(off == 0);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) off += bowl.cells[3 * f + k] == F(static_cast<Eigen::Index>(f), k) ? 0 : 1;
  CHECK(off == 0);

  const auto& t = s.tally;
  std::map<std::string, std::vector<double>> expected;
  int untouched = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const auto i = static_cast<Eigen::Index>(f);
    const Vec3 a = V.row(F(i, 0)).transpose(), b = V.row(F(i, 1)).transpose(), d = V.row(F(i, 2)).transpose();
    const double area = 0.5 * (b - a).cross(d - a).norm();
    const bool touched = t.contact_time_s[f] > 0;
    untouched += touched ? 0 : 1;
    expected["shear_power_W"].push_back(t.shear_energy_J[f] / T);
    expected["shear_power_density_W_m2"].push_back(t.shear_energy_J[f] / T / area);
    expected["slip_power_W"].push_back(t.slip_energy_J[f] / T);
    expected["pressure_Pa"].push_back(t.normal_impulse_N_s[f] / T / area);
    expected["sliding_speed_m_s"].push_back(touched ? t.sliding_distance_m[f] / t.contact_time_s[f] : 0.0);
    expected["touched"].push_back(touched ? 1.0 : 0.0);
    expected["last_erosion_depth_m"].push_back(s.wear.last_depth_m[f]);
    expected["contact_steps"].push_back(static_cast<double>(t.contact_steps[f]));
    expected["contacts_started"].push_back(static_cast<double>(t.contacts_started[f]));
  }
  CHECK(untouched > 0);           // some triangles untouched: the 0 and the flag are tested
  CHECK(untouched < int(nf));     // and some touched
  for (const auto& [name, values] : expected) {
    INFO(name);
    const ExportArray& got = field(bowl.cell_data, name);
    REQUIRE(got.values.size() == nf);
    int wrong = 0;
    for (std::size_t f = 0; f < nf; ++f) wrong += close(got.values[f], values[f]) ? 0 : 1;
    CHECK(wrong == 0);
    CHECK(got.values == field(own.cell_data, name).values);  // fields do not depend on the frame
  }
  CHECK(field(bowl.cell_data, "touched").integer);
  CHECK(field(bowl.point_data, "cumulative_wear_depth_m").values == s.wear.vertex_depth_m);

  // Particles: positions and vectors turned by -angle in the blade frame; cylindrical components
  // from e_r = (x, y, 0) / sqrt(x^2 + y^2), e_theta = e_z x e_r, the same in both frames.
  const ExportMesh pb = particle_export_mesh(s, ExportFrame::bowl);
  const ExportMesh pf = particle_export_mesh(s, ExportFrame::blade);
  const auto& P = s.particles;
  const std::size_t np = P.size();
  REQUIRE(pb.point_count() == np);
  REQUIRE(pb.cell_count() == np);
  REQUIRE(pb.nodes_per_cell == 1);
  off = 0;
  double v_max = 0.0;
  for (std::size_t i = 0; i < np; ++i) {
    const Vec3 x = P.x_m[i], v = P.v_m_s[i];
    v_max = std::max(v_max, v.norm());
    const double rho = std::hypot(x.x(), x.y());
    const Vec3 e_r(x.x() / rho, x.y() / rho, 0.0), e_t(-x.y() / rho, x.x() / rho, 0.0);
    const Vec3 x_blade(c * x.x() + sn * x.y(), -sn * x.x() + c * x.y(), x.z());
    const Vec3 v_blade(c * v.x() + sn * v.y(), -sn * v.x() + c * v.y(), v.z());
    for (int k = 0; k < 3; ++k) {
      off += pb.points_m[3 * i + k] == x[k] ? 0 : 1;
      off += close(pf.points_m[3 * i + k], x_blade[k]) ? 0 : 1;
      off += field(pb.point_data, "velocity_m_s").values[3 * i + k] == v[k] ? 0 : 1;
      off += std::abs(field(pf.point_data, "velocity_m_s").values[3 * i + k] - v_blade[k]) <= 1e-13 * v.norm() ? 0 : 1;
    }
    const double floor = 1e-13 * v.norm();
    off += std::abs(field(pb.point_data, "v_radial_m_s").values[i] - v.dot(e_r)) <= floor ? 0 : 1;
    off += std::abs(field(pb.point_data, "v_tangential_m_s").values[i] - v.dot(e_t)) <= floor ? 0 : 1;
    off += field(pb.point_data, "v_vertical_m_s").values[i] == v.z() ? 0 : 1;
    off += field(pb.point_data, "radius_m").values[i] == P.radius_m[i] ? 0 : 1;
    off += field(pb.point_data, "id").values[i] == static_cast<double>(P.id[i]) ? 0 : 1;
    off += close(field(pb.point_data, "spin_rad_s").values[i], P.omega_rad_s[i].norm()) ? 0 : 1;
    off += field(pf.point_data, "v_radial_m_s").values[i] == field(pb.point_data, "v_radial_m_s").values[i] ? 0 : 1;
  }
  CHECK(off == 0);
  CHECK(v_max > 0.0);

  const ExportStamp stamp = export_stamp(s);
  CHECK(stamp.time_s == s.clock.time_s);
  CHECK(stamp.step_index == 0);
  CHECK(stamp.window_fraction == Approx(0.5).margin(0.01));
}

TEST_CASE("export: a run folder, --force, names that collide, and --check of a moved .h5", "[run][export]") {
  const std::string run = scratch("xrun");
  fs::create_directories(run);
  REQUIRE(run_cli("init " + source_path("tests/cases/tiny.ini") + " -o " + run + "/step-000.h5 --quiet").exit_code == 0);
  REQUIRE(run_cli("run " + run + "/step-000.h5 --steps 2 --dir " + run + " --quiet").exit_code == 0);
  const std::string out = scratch("xout");
  const Run first = run_cli("export " + run + " -o " + out + " --format all");
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  for (const char* f : {"step-000-blade.vtp", "step-002-particles.vtp", "blade.pvd", "particles.pvd", "step-001-blade.xdmf",
                        "step-001-particles.xdmf", "step-001.xdmf.h5", "blade-series.xdmf", "particles-series.xdmf"})
    CHECK(fs::exists(fs::path(out) / f));
  // The collection lists the three checkpoints in simulated time, with their step indices.
  const std::string pvd = slurp(out + "/blade.pvd");
  const std::regex entry("timestep=\"([^\"]+)\" part=\"0\" step_index=\"([0-9]+)\"[^>]*file=\"([^\"]+)\"");
  std::vector<std::string> files;
  double last_t = -1.0;
  int step = 0;
  for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), entry); it != std::sregex_iterator(); ++it, ++step) {
    const double t = std::stod((*it)[1]);
    CHECK(t > last_t);
    last_t = t;
    CHECK(std::stoi((*it)[2]) == step);
    files.push_back((*it)[3]);
  }
  CHECK(files == std::vector<std::string>{"step-000-blade.vtp", "step-001-blade.vtp", "step-002-blade.vtp"});
  CHECK(last_t == read_checkpoint(run + "/step-002.h5").clock.time_s);

  const Run again = run_cli("export " + run + " -o " + out + " --format all");
  CHECK(again.exit_code == 1);
  CHECK_THAT(again.output, Catch::Matchers::Contains("exists; use --force to overwrite"));
  CHECK(run_cli("export " + run + " -o " + out + " --format all --force").exit_code == 0);
  // A folder of exports holds no checkpoints (its *.xdmf.h5 files are passed over): refused.
  const Run exports = run_cli("export " + out + " -o " + scratch("xout3"));
  CHECK(exports.exit_code == 1);
  CHECK_THAT(exports.output, Catch::Matchers::Contains("holds no checkpoints"));

  fs::create_directories(scratch("other"));
  fs::copy_file(run + "/step-001.h5", scratch("other/step-001.h5"));
  const Run twice = run_cli("export " + run + " " + scratch("other/step-001.h5") + " -o " + scratch("xout2"));
  CHECK(twice.exit_code == 1);
  CHECK_THAT(twice.output, Catch::Matchers::Contains("have the same name"));
  CHECK(!fs::exists(scratch("xout2/blade.pvd")));

  CHECK(run_cli("export --check " + out + "/step-001-blade.xdmf").exit_code == 0);
  fs::rename(out + "/step-001.xdmf.h5", scratch("moved.xdmf.h5"));
  const Run moved = run_cli("export --check " + out + "/step-001-blade.xdmf");
  CHECK(moved.exit_code == 1);
  CHECK_THAT(moved.output, Catch::Matchers::Contains("step-001.xdmf.h5', which is not at"));
  CHECK(run_cli("export " + run + " -o " + out + " --format nope").exit_code == 2);
  CHECK(run_cli("export " + run + " -o " + out + " --frame nope").exit_code == 2);
}
