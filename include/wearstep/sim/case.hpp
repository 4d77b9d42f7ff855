#pragma once
// The case: every input of a run, as a plain struct (SI units throughout). The simulation
// reads it; io/case.hpp fills and validates it from an INI file (read_case_file), and the
// checkpoint stores the resolved text (case_to_ini) so a restart re-parses exactly the same
// values.
#include <cstdint>
#include <string>
#include <vector>

namespace wearstep {

struct BowlSpec {
  double diameter_m = 0.0;  // inner diameter of the cylindrical wall; floor is the plane z = 0
  // "full", or "half": only the half y >= 0 is simulated, with a periodic seam along y = 0 (the
  // two-armed blade and the round bowl are unchanged by a half turn about z). particles.count is
  // the whole bowl's count; the half holds (count + 1) / 2.
  std::string symmetry = "full";
  bool half() const { return symmetry == "half"; }
};

struct BladeSpec {
  double height_m = 0.0;            // vertical extent of the rectangular blade
  double thickness_m = 0.0;         // extent across the blade (blade-frame y)
  double floor_clearance_m = 0.0;   // gap between floor and blade underside
  double wall_clearance_m = 0.0;    // gap between blade tips and bowl wall
  double edge_length_m = 0.0;       // target triangle edge length of the blade mesh
  double rpm = 0.0;                 // revolutions per minute, counter-clockwise about +z
  double initial_angle_rad = 0.0;   // blade angle at the start of init
  // Derived: blade length = bowl diameter - 2 * wall clearance.
};

struct ParticleSpec {
  std::string shape = "sphere";     // "sphere" or "superquadric"
  std::int64_t count = 0;
  double d_min_m = 0.0;             // diameter, uniform distribution in [d_min, d_max]; super-quadrics:
  double d_max_m = 0.0;             // the equivalent-volume diameter (6 V / pi)^(1/3)
  double density_kg_m3 = 0.0;
  // Super-quadric shapes, each drawn uniformly in [min, max] (paper eq 4: 2.5 < m < 6,
  // 0.5 < b/a, c/a < 1).
  double blockiness_min = 2.5, blockiness_max = 6.0;
  double aspect_b_min = 0.5, aspect_b_max = 1.0;
  double aspect_c_min = 0.5, aspect_c_max = 1.0;
  bool superquadric() const { return shape == "superquadric"; }
};

// Super-quadric contact detection (contact/superquadric_contact.hpp).
struct SuperquadricSpec {
  double tolerance = 1e-12;            // Newton decrement relative to the smallest half-extent
  std::int64_t max_iterations = 40;
  std::int64_t fallback_max_iterations = 120;
  double max_failure_rate = 1e-3;      // failures / evaluated above which a step stops
};

struct ContactSpec {
  double k_n_N_per_m = 0.0;          // normal spring stiffness
  double kt_over_kn = 0.0;           // tangential / normal stiffness ratio
  double restitution = 0.0;          // particle-particle restitution e: the mean rebound ratio of a collision at
                                     // the run's time step (damping solved for it, docs/physics.md section 2)
  double friction = 0.0;             // particle-particle Coulomb coefficient
  double wall_restitution = 0.0;     // particle-bowl and particle-blade
  double wall_friction = 0.0;
  double tangential_damping = 1.0;   // tangential dashpot damping ratio as a multiple of the normal one
};

struct TimeSpec {
  double steps_per_collision = 20.0; // dt = t_c(smallest pair) / steps_per_collision
  double dt_s = 0.0;                 // 0: derived from steps_per_collision; > 0: forced
  double window_revolutions = 2.0;   // blade revolutions per wear window (one `step`)
  double warmup_revolutions = 0.5;   // revolutions turned by `init` after settling
  double settle_s = 0.3;             // settling time under gravity in `init`, blade still
  double proxy_settle_s = 0.0;       // super-quadrics: the first part of settle_s run with bounding spheres
};

struct WearSpec {
  double alpha_m_per_W = 0.0;          // W_E = alpha S_E (paper eq 6); 0: calibrate on the first window
  double target_depth_m = 2.5e-4;      // calibration target: largest W_E of the first window (paper: 0.25 mm)
  std::string driver = "shear";        // "shear" (paper eq 5) or "slip" (Coulomb dissipation)
  double feature_angle_deg = 30.0;     // dihedral deviation above which an original edge is sharp
  double mass_balance_tolerance = 0.05; // |volume lost / sum W_E A_E - 1| allowed per erosion
  // The law (docs/physics.md section 7): "per_triangle", W_E = alpha S_E (the paper), or
  // "per_area", W_E = alpha_A S_E / A_E, which does not depend on the triangle size.
  std::string law = "per_triangle";
  double alpha_m3_per_W = 0.0;          // alpha_A of the per-area law; 0: calibrate on the first window
  double smoothing_length_m = 0.0;      // radius of the surface disc the power per area is averaged over; 0: off
  std::string calibration = "max";      // statistic of the field that gets target_depth_m: max or percentile
  double calibration_percentile = 99.0; // for calibration = percentile: per cent of the touched area below it
  // After an erosion whose worn mesh has a triangle of quality below this, the mesh is improved
  // (wear/mesh_improve.hpp); 0: never. Not in a half bowl (docs/physics.md section 7).
  double min_triangle_quality = 0.5;
};

struct InitSpec {
  std::uint64_t seed = 1;            // random seed for diameters and placement
};

struct Case {
  std::string name;                  // [case] name
  std::string source;                // where the text came from (file path or "checkpoint"): for messages
  BowlSpec bowl;
  BladeSpec blade;
  ParticleSpec particles;
  ContactSpec contact;
  TimeSpec time;
  InitSpec init;
  WearSpec wear;
  SuperquadricSpec superquadric;
  double gravity_m_s2 = 9.81;        // [gravity] g, acting along -z
  double skin_fraction = 0.2;        // [neighbour] skin: Verlet-list margin as a fraction of d_max

  double blade_length_m() const { return bowl.diameter_m - 2.0 * blade.wall_clearance_m; }
  double blade_omega_rad_s() const { return blade.rpm * 2.0 * 3.14159265358979323846 / 60.0; }
};

}  // namespace wearstep
