// The case-file schema: the table of every key, and a key's value and range as text.
#include "case_keys.hpp"

#include <charconv>
#include <cmath>

namespace wearstep::case_schema {
namespace {

constexpr Range above(double v) { return {{v, false}, {kInf, true}}; }
constexpr Range at_least(double v) { return {{v, true}, {kInf, true}}; }
constexpr Range open_closed(double lo, double hi) { return {{lo, false}, {hi, true}}; }

constexpr KeySpec kSchema[] = {
    {.key = "case.name", .field = [](Case& c) -> auto& { return c.name; }, .unit = "-",
     .required = true, .description = "case name, for messages and output names"},

    {.key = "bowl.diameter_m", .field = [](Case& c) -> auto& { return c.bowl.diameter_m; },
     .unit = "m", .required = true, .range = above(0), .description = "inner bowl diameter"},
    {.key = "bowl.symmetry", .field = [](Case& c) -> auto& { return c.bowl.symmetry; },
     .unit = "-", .allowed = "full|half",
     .refusal = "the bowl is simulated whole (full) or as the half y >= 0 with a periodic seam (half)",
     .description = "full, or half: the half bowl y >= 0 with a periodic seam at 0 and 180 degrees (the "
                    "two-armed blade's symmetry), half the particles; torque and wear count both halves"},

    {.key = "blade.height_m", .field = [](Case& c) -> auto& { return c.blade.height_m; },
     .unit = "m", .required = true, .range = above(0),
     .description = "blade height (vertical extent)"},
    {.key = "blade.thickness_m", .field = [](Case& c) -> auto& { return c.blade.thickness_m; },
     .unit = "m", .required = true, .range = above(0),
     .description = "blade thickness (extent across the blade)"},
    {.key = "blade.floor_clearance_m",
     .field = [](Case& c) -> auto& { return c.blade.floor_clearance_m; }, .unit = "m",
     .required = true, .range = above(0),
     .description = "gap between bowl floor and blade underside"},
    {.key = "blade.wall_clearance_m",
     .field = [](Case& c) -> auto& { return c.blade.wall_clearance_m; }, .unit = "m",
     .required = true, .range = above(0),
     .description = "gap between blade tips and bowl wall (blade length = diameter - 2 * gap)"},
    {.key = "blade.edge_length_m", .field = [](Case& c) -> auto& { return c.blade.edge_length_m; },
     .unit = "m", .required = true, .range = above(0),
     .description = "target triangle edge length of the blade mesh"},
    {.key = "blade.rpm", .field = [](Case& c) -> auto& { return c.blade.rpm; }, .unit = "rev/min",
     .required = true, .range = above(0),
     .description = "blade speed, counter-clockwise about +z"},
    {.key = "blade.initial_angle_rad",
     .field = [](Case& c) -> auto& { return c.blade.initial_angle_rad; }, .unit = "rad",
     .description = "blade angle at the start of init"},

    {.key = "particles.shape", .field = [](Case& c) -> auto& { return c.particles.shape; },
     .unit = "-", .allowed = "sphere|superquadric",
     .refusal = "particles are spheres or super-quadrics |x/a|^m + |y/b|^m + |z/c|^m = 1",
     .description = "particle shape: sphere (fast path) or superquadric (paper eq 4)"},
    {.key = "particles.count", .field = [](Case& c) -> auto& { return c.particles.count; },
     .unit = "-", .required = true, .range = at_least(1), .description = "number of particles"},
    {.key = "particles.d_min_m", .field = [](Case& c) -> auto& { return c.particles.d_min_m; },
     .unit = "m", .required = true, .range = above(0),
     .description = "smallest particle diameter (uniform in [d_min, d_max])"},
    {.key = "particles.d_max_m", .field = [](Case& c) -> auto& { return c.particles.d_max_m; },
     .unit = "m", .required = true, .range = above(0),
     .description = "largest particle diameter"},
    {.key = "particles.density_kg_m3",
     .field = [](Case& c) -> auto& { return c.particles.density_kg_m3; }, .unit = "kg/m^3",
     .required = true, .range = above(0), .description = "particle material density"},
    // The paper's particles (eq 4): 2.5 < m < 6, 0.5 < b/a, c/a < 1. Each is drawn uniformly.
    {.key = "particles.blockiness_min",
     .field = [](Case& c) -> auto& { return c.particles.blockiness_min; }, .unit = "-",
     .range = {{2.0, true}, {20.0, true}},
     .description = "super-quadric: smallest blockiness m (2 = ellipsoid; convex needs m >= 2)"},
    {.key = "particles.blockiness_max",
     .field = [](Case& c) -> auto& { return c.particles.blockiness_max; }, .unit = "-",
     .range = {{2.0, true}, {20.0, true}}, .description = "super-quadric: largest blockiness m"},
    {.key = "particles.aspect_b_min",
     .field = [](Case& c) -> auto& { return c.particles.aspect_b_min; }, .unit = "-",
     .range = {{0.2, true}, {1.0, true}}, .description = "super-quadric: smallest b/a"},
    {.key = "particles.aspect_b_max",
     .field = [](Case& c) -> auto& { return c.particles.aspect_b_max; }, .unit = "-",
     .range = {{0.2, true}, {1.0, true}}, .description = "super-quadric: largest b/a"},
    {.key = "particles.aspect_c_min",
     .field = [](Case& c) -> auto& { return c.particles.aspect_c_min; }, .unit = "-",
     .range = {{0.2, true}, {1.0, true}}, .description = "super-quadric: smallest c/a"},
    {.key = "particles.aspect_c_max",
     .field = [](Case& c) -> auto& { return c.particles.aspect_c_max; }, .unit = "-",
     .range = {{0.2, true}, {1.0, true}}, .description = "super-quadric: largest c/a"},

    {.key = "superquadric.tolerance",
     .field = [](Case& c) -> auto& { return c.superquadric.tolerance; }, .unit = "-",
     .range = {{1e-15, true}, {1e-3, true}},
     .description = "Newton stop: predicted overlap error relative to the smallest half-extent"},
    {.key = "superquadric.max_iterations",
     .field = [](Case& c) -> auto& { return c.superquadric.max_iterations; }, .unit = "-",
     .range = {{1, true}, {1000, true}}, .description = "Newton iterations before the fallback runs"},
    {.key = "superquadric.fallback_max_iterations",
     .field = [](Case& c) -> auto& { return c.superquadric.fallback_max_iterations; }, .unit = "-",
     .range = {{1, true}, {10000, true}},
     .description = "expanding-polytope iterations before a contact counts as failed"},
    {.key = "superquadric.max_failure_rate",
     .field = [](Case& c) -> auto& { return c.superquadric.max_failure_rate; }, .unit = "-",
     .range = {{0.0, true}, {1.0, true}},
     .description = "failed contact searches per evaluated one above which a step stops"},

    {.key = "contact.k_n_N_per_m", .field = [](Case& c) -> auto& { return c.contact.k_n_N_per_m; },
     .unit = "N/m", .required = true, .range = above(0),
     .description = "normal spring stiffness"},
    // k_t/k_n above 1 is outside what elasticity gives (Mindlin: 2(1-nu)/(2-nu) in [2/3, 1]).
    {.key = "contact.kt_over_kn", .field = [](Case& c) -> auto& { return c.contact.kt_over_kn; },
     .unit = "-", .required = true, .range = open_closed(0, 1),
     .description = "tangential / normal spring stiffness ratio"},
    {.key = "contact.restitution", .field = [](Case& c) -> auto& { return c.contact.restitution; },
     .unit = "-", .required = true, .range = open_closed(0, 1),
     .description = "particle-particle restitution (sets the dashpot; force clipped at zero)"},
    {.key = "contact.friction", .field = [](Case& c) -> auto& { return c.contact.friction; },
     .unit = "-", .required = true, .range = at_least(0),
     .description = "particle-particle Coulomb friction coefficient"},
    {.key = "contact.wall_restitution",
     .field = [](Case& c) -> auto& { return c.contact.wall_restitution; }, .unit = "-",
     .required = true, .range = open_closed(0, 1),
     .description = "particle-wall restitution (bowl and blade)"},
    {.key = "contact.wall_friction",
     .field = [](Case& c) -> auto& { return c.contact.wall_friction; }, .unit = "-",
     .required = true, .range = at_least(0),
     .description = "particle-wall Coulomb friction coefficient (bowl and blade)"},
    {.key = "contact.tangential_damping",
     .field = [](Case& c) -> auto& { return c.contact.tangential_damping; }, .unit = "-",
     .range = at_least(0),
     .description = "tangential dashpot damping ratio as a multiple of the normal one"},

    // Velocity Verlet needs at least 5 steps per contact to resolve a collision.
    {.key = "time.steps_per_collision",
     .field = [](Case& c) -> auto& { return c.time.steps_per_collision; }, .unit = "-",
     .range = at_least(5),
     .description = "time steps per collision of the smallest pair: dt = t_c / this"},
    {.key = "time.dt_s", .field = [](Case& c) -> auto& { return c.time.dt_s; }, .unit = "s",
     .range = at_least(0),
     .description = "forced time step; 0 derives it from steps_per_collision"},
    {.key = "time.window_revolutions",
     .field = [](Case& c) -> auto& { return c.time.window_revolutions; }, .unit = "rev",
     .range = above(0), .description = "blade revolutions per wear window (one step)"},
    {.key = "time.warmup_revolutions",
     .field = [](Case& c) -> auto& { return c.time.warmup_revolutions; }, .unit = "rev",
     .range = at_least(0), .description = "revolutions turned by init after settling"},
    {.key = "time.settle_s", .field = [](Case& c) -> auto& { return c.time.settle_s; },
     .unit = "s", .range = at_least(0),
     .description = "settling time under gravity in init, blade still"},
    {.key = "time.proxy_settle_s", .field = [](Case& c) -> auto& { return c.time.proxy_settle_s; },
     .unit = "s", .range = at_least(0),
     .description = "super-quadrics: the first part of settle_s with each particle as its bounding sphere (cheap)"},

    {.key = "init.seed", .field = [](Case& c) -> auto& { return c.init.seed; }, .unit = "-",
     .description = "random seed for diameters and placement"},

    {.key = "gravity.g_m_s2", .field = [](Case& c) -> auto& { return c.gravity_m_s2; },
     .unit = "m/s^2", .range = at_least(0),
     .description = "gravitational acceleration, acting along -z"},

    {.key = "wear.alpha_m_per_W", .field = [](Case& c) -> auto& { return c.wear.alpha_m_per_W; },
     .unit = "m/W", .range = at_least(0),
     .description = "wear coefficient, W_E = alpha S_E (paper eq 6); 0: calibrate on the first window"},
    {.key = "wear.target_depth_m", .field = [](Case& c) -> auto& { return c.wear.target_depth_m; },
     .unit = "m", .range = above(0),
     .description = "calibration: wear depth of the first window at wear.calibration's statistic (by default "
                    "its largest triangle depth)"},
    {.key = "wear.driver", .field = [](Case& c) -> auto& { return c.wear.driver; }, .unit = "-",
     .allowed = "shear|slip", .refusal = "the wear driver is the shear power or the slip dissipation",
     .description = "tally that drives wear: shear (sum |F_t.v_t| dt, the paper) or slip (Coulomb dissipation)"},
    {.key = "wear.feature_angle_deg", .field = [](Case& c) -> auto& { return c.wear.feature_angle_deg; },
     .unit = "deg", .range = open_closed(0, 90),
     .description = "edges of the original blade bent by more than this are sharp and kept sharp"},
    {.key = "wear.law", .field = [](Case& c) -> auto& { return c.wear.law; }, .unit = "-",
     .allowed = "per_triangle|per_area",
     .refusal = "the wear law is per_triangle (W_E = alpha S_E) or per_area (W_E = alpha_A S_E / A_E)",
     .description = "wear law: per_triangle, W_E = alpha S_E (the paper, grows with the triangle size), or "
                    "per_area, W_E = alpha_A S_E / A_E (the same on any mesh)"},
    {.key = "wear.alpha_m3_per_W", .field = [](Case& c) -> auto& { return c.wear.alpha_m3_per_W; },
     .unit = "m^3/W", .range = at_least(0),
     .description = "wear coefficient of the per-area law, W_E = alpha_A S_E / A_E; 0: calibrate on the first "
                    "window (a per-triangle alpha converts as alpha_A = alpha x the mean triangle area)"},
    {.key = "wear.smoothing_length_m", .field = [](Case& c) -> auto& { return c.wear.smoothing_length_m; },
     .unit = "m", .range = at_least(0),
     .description = "radius of the disc on the blade surface (never across a sharp edge) over which the power "
                    "per area is averaged before it becomes wear, each face keeping its total; 0: off"},
    {.key = "wear.calibration", .field = [](Case& c) -> auto& { return c.wear.calibration; }, .unit = "-",
     .allowed = "max|percentile",
     .refusal = "alpha is calibrated on the field's max or on a percentile of it",
     .description = "what gets wear.target_depth_m when alpha is calibrated: max (the largest value of the "
                    "field, the paper's hottest triangle) or percentile (wear.calibration_percentile of it, "
                    "robust to a single noisy triangle)"},
    {.key = "wear.calibration_percentile",
     .field = [](Case& c) -> auto& { return c.wear.calibration_percentile; }, .unit = "%",
     .range = open_closed(0, 100),
     .description = "calibration = percentile: the per cent of the touched blade area whose wear is at most "
                    "wear.target_depth_m"},
    {.key = "wear.mass_balance_tolerance",
     .field = [](Case& c) -> auto& { return c.wear.mass_balance_tolerance; }, .unit = "-",
     .range = open_closed(0, 1),
     .description = "largest accepted |volume lost / sum W_E A_E - 1| of one erosion"},
    {.key = "wear.min_triangle_quality",
     .field = [](Case& c) -> auto& { return c.wear.min_triangle_quality; }, .unit = "-",
     .range = {{0.0, true}, {1.0, false}},
     .description = "after an erosion leaving a triangle of quality (4 sqrt(3) A / sum l^2) below this, flip edges "
                    "and move vertices within the surface to raise it (full bowl only); 0: off. 0.5: the mini "
                    "blade stays above it for 12 windows without (the same bits), and improving costs "
                    "milliseconds (docs/decisions.md)"},

    {.key = "neighbour.skin_fraction", .field = [](Case& c) -> auto& { return c.skin_fraction; },
     .unit = "-", .range = open_closed(0, 2),
     .description = "Verlet-list skin as a fraction of d_max"},
};

template <class Int>
std::string format_integer(Int v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace

std::span<const KeySpec> keys() { return kSchema; }

const KeySpec* find_key(std::string_view key) {
  for (const KeySpec& spec : keys()) {
    if (spec.key == key) return &spec;
  }
  return nullptr;
}

std::pair<std::string_view, std::string_view> split_key(std::string_view key) {
  const auto dot = key.find('.');
  if (dot == std::string_view::npos) return {{}, key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

// Shortest text that reads back to the same double (std::to_chars guarantees the round trip),
// so resolved files stay readable: 0.2 rather than 0.20000000000000001.
std::string format_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string value_text(const KeySpec& spec, Case& c) {
  if (const auto* f = std::get_if<DoubleField>(&spec.field)) return format_double((*f)(c));
  if (const auto* f = std::get_if<Int64Field>(&spec.field)) return format_integer((*f)(c));
  if (const auto* f = std::get_if<UInt64Field>(&spec.field)) return format_integer((*f)(c));
  return (*std::get<StringField>(spec.field))(c);
}

std::string range_text(const Range& r) {
  const bool has_lower = std::isfinite(r.lower.value);
  const bool has_upper = std::isfinite(r.upper.value);
  if (!has_lower && !has_upper) return "any";
  if (!has_upper) return (r.lower.inclusive ? ">= " : "> ") + format_double(r.lower.value);
  if (!has_lower) return (r.upper.inclusive ? "<= " : "< ") + format_double(r.upper.value);
  return std::string("in ") + (r.lower.inclusive ? "[" : "(") + format_double(r.lower.value) +
         ", " + format_double(r.upper.value) + (r.upper.inclusive ? "]" : ")");
}

}  // namespace wearstep::case_schema
