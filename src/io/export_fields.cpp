// The fields of the exports, computed once from a State for every file format
// (include/wearstep/io/export.hpp; docs/export.md lists them).
#include <cmath>
#include <cstddef>

#include "export_parts.hpp"
#include "wearstep/geometry/mesh_measures.hpp"
#include "wearstep/io/export.hpp"

namespace wearstep {

using export_parts::window_time_s;

namespace {

// Rotation about +z taking the chosen frame's coordinates from the bowl frame: identity for the
// bowl frame (particles), Rz(angle) for the blade's vertices into the bowl frame, and so on.
struct Turn {
  double c = 1, s = 0;
  static Turn by(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }
  Vec3 operator()(const Vec3& v) const { return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()}; }
};

void push3(std::vector<double>& out, const Vec3& v) {
  out.push_back(v.x());
  out.push_back(v.y());
  out.push_back(v.z());
}

ExportArray array(const std::string& name, int components = 1, bool integer = false) {
  return ExportArray{name, components, integer, {}};
}

}  // namespace

ExportStamp export_stamp(const State& s) {
  const auto& c = s.clock;
  return {c.time_s, c.windows_done,
          c.window_steps_total > 0 ? static_cast<double>(c.window_steps_done) / static_cast<double>(c.window_steps_total) : 0.0,
          s.blade.angle_rad};
}

ExportMesh blade_export_mesh(const State& s, ExportFrame frame) {
  const auto& V = s.blade.V_m;
  const auto& F = s.blade.F;
  const auto nv = static_cast<std::size_t>(V.rows()), nf = static_cast<std::size_t>(F.rows());
  const Turn turn = frame == ExportFrame::bowl ? Turn::by(s.blade.angle_rad) : Turn{};
  ExportMesh m;
  m.name = "blade";
  m.nodes_per_cell = 3;
  for (std::size_t v = 0; v < nv; ++v) push3(m.points_m, turn(V.row(static_cast<Eigen::Index>(v)).transpose()));
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) m.cells.push_back(F(static_cast<Eigen::Index>(f), k));

  const double T = window_time_s(s);
  const auto& t = s.tally;
  ExportArray shear = array("shear_power_W");
  ExportArray shear_density = array("shear_power_density_W_m2");
  ExportArray slip = array("slip_power_W");
  ExportArray pressure = array("pressure_Pa");
  ExportArray speed = array("sliding_speed_m_s");
  ExportArray touched = array("touched", 1, true);
  ExportArray last_depth = array("last_erosion_depth_m");
  ExportArray steps = array("contact_steps", 1, true);
  ExportArray started = array("contacts_started", 1, true);
  for (std::size_t f = 0; f < nf; ++f) {
    const double area = triangle_area_m2(V, F, static_cast<int>(f));
    const bool in_contact = t.contact_time_s[f] > 0;
    // Before the first step of a window there is no time to divide by: powers are 0, as the
    // tallies are.
    shear.values.push_back(T > 0 ? t.shear_energy_J[f] / T : 0.0);
    shear_density.values.push_back(T > 0 ? t.shear_energy_J[f] / T / area : 0.0);
    slip.values.push_back(T > 0 ? t.slip_energy_J[f] / T : 0.0);
    pressure.values.push_back(T > 0 ? t.normal_impulse_N_s[f] / T / area : 0.0);
    speed.values.push_back(in_contact ? t.sliding_distance_m[f] / t.contact_time_s[f] : 0.0);
    touched.values.push_back(in_contact ? 1.0 : 0.0);
    last_depth.values.push_back(f < s.wear.last_depth_m.size() ? s.wear.last_depth_m[f] : 0.0);
    steps.values.push_back(static_cast<double>(t.contact_steps[f]));
    started.values.push_back(static_cast<double>(t.contacts_started[f]));
  }
  ExportArray depth = array("cumulative_wear_depth_m");
  for (std::size_t v = 0; v < nv; ++v) depth.values.push_back(v < s.wear.vertex_depth_m.size() ? s.wear.vertex_depth_m[v] : 0.0);
  m.cell_data = {std::move(shear), std::move(shear_density), std::move(slip), std::move(pressure), std::move(speed),
                 std::move(touched), std::move(last_depth), std::move(steps), std::move(started)};
  m.point_data = {std::move(depth)};
  return m;
}

ExportMesh particle_export_mesh(const State& s, ExportFrame frame) {
  const auto& P = s.particles;
  const std::size_t n = P.size();
  const Turn turn = frame == ExportFrame::blade ? Turn::by(-s.blade.angle_rad) : Turn{};
  ExportMesh m;
  m.name = "particles";
  m.nodes_per_cell = 1;
  for (std::size_t i = 0; i < n; ++i) {
    push3(m.points_m, turn(P.x_m[i]));
    m.cells.push_back(static_cast<std::int64_t>(i));
  }
  ExportArray id = array("id", 1, true);
  ExportArray radius = array("radius_m");
  ExportArray velocity = array("velocity_m_s", 3);
  ExportArray v_r = array("v_radial_m_s");
  ExportArray v_t = array("v_tangential_m_s");
  ExportArray v_z = array("v_vertical_m_s");
  ExportArray omega = array("omega_rad_s", 3);
  ExportArray spin = array("spin_rad_s");
  ExportArray ha = array("half_extent_a_m");
  ExportArray hb = array("half_extent_b_m");
  ExportArray hc = array("half_extent_c_m");
  ExportArray blockiness = array("blockiness");
  ExportArray axis_a = array("axis_a_m", 3);
  ExportArray axis_b = array("axis_b_m", 3);
  ExportArray axis_c = array("axis_c_m", 3);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = P.x_m[i];
    const Vec3& v = P.v_m_s[i];
    const double rho = std::hypot(x.x(), x.y());
    // On the axis the radial direction is undefined; +x (of the bowl frame) is taken.
    const Vec3 e_r = rho > 0 ? Vec3(x.x() / rho, x.y() / rho, 0.0) : Vec3(1, 0, 0);
    id.values.push_back(static_cast<double>(P.id[i]));
    radius.values.push_back(P.radius_m[i]);
    push3(velocity.values, turn(v));
    v_r.values.push_back(v.dot(e_r));
    v_t.values.push_back(v.dot(Vec3::UnitZ().cross(e_r)));
    v_z.values.push_back(v.z());
    push3(omega.values, turn(P.omega_rad_s[i]));
    spin.values.push_back(P.omega_rad_s[i].norm());
    ha.values.push_back(P.shape[i][0]);
    hb.values.push_back(P.shape[i][1]);
    hc.values.push_back(P.shape[i][2]);
    blockiness.values.push_back(P.shape[i][3]);
    const Quat q = particle_orientation(P, i);
    push3(axis_a.values, turn(q * (P.shape[i][0] * Vec3::UnitX())));
    push3(axis_b.values, turn(q * (P.shape[i][1] * Vec3::UnitY())));
    push3(axis_c.values, turn(q * (P.shape[i][2] * Vec3::UnitZ())));
  }
  m.point_data = {std::move(id), std::move(radius), std::move(velocity), std::move(v_r),    std::move(v_t),
                  std::move(v_z), std::move(omega),  std::move(spin),     std::move(ha),     std::move(hb),
                  std::move(hc), std::move(blockiness), std::move(axis_a), std::move(axis_b), std::move(axis_c)};
  return m;
}

}  // namespace wearstep
