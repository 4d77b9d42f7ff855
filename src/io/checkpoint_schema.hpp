#pragma once
// The checkpoint schema of docs/checkpoint.md, listed once (private to src/io).
//
// walk_trajectory and walk_provenance name every group and dataset of a checkpoint with the
// State member it holds. The writer, the reader, the consistency check and the content hash are
// visitors over this one list, so they cannot drift apart. A visitor has group(path),
// array(path, v, tag), vecs(path, v, tag), optional_array(path, v, tag, since_version),
// matrix(path, m, tag), scalar(path, x), optional_scalar(path, x, since_version), text(path, s)
// and optional_text(path, s, since_version). An optional entry is absent from files older than
// its version and then reads as zero (or ""); the content hash leaves out an all-zero one, so
// a state that does not use it hashes as it did before the entry existed.
#include <cstddef>
#include <map>
#include <string>

#include "wearstep/state/state.hpp"

namespace wearstep::checkpoint_io {

// Optional arrays (added in a later format) hold numbers or 3-vectors; their "absent" value is
// zero either way.
template <class T>
constexpr bool is_vec = requires { T::RowsAtCompileTime; };
template <class T>
T zero_of() {
  if constexpr (is_vec<T>)
    return T::Zero();
  else
    return T{};
}

// Everything that decides the future trajectory (and so the content hash). `tag` names a row
// count shared by several arrays: the first array with a tag defines the count, every later one
// must match it.
template <class S, class V>
void walk_trajectory(S& s, V& v) {
  auto& p = s.particles;
  v.group("/particles");
  v.array("/particles/id", p.id, "particles");
  v.array("/particles/radius_m", p.radius_m, "particles");
  v.array("/particles/mass_kg", p.mass_kg, "particles");
  v.vecs("/particles/inertia_kg_m2", p.inertia_kg_m2, "particles");
  v.vecs("/particles/shape", p.shape, "particles");
  v.vecs("/particles/orientation", p.orientation, "particles");
  v.vecs("/particles/x_m", p.x_m, "particles");
  v.vecs("/particles/v_m_s", p.v_m_s, "particles");
  v.vecs("/particles/omega_rad_s", p.omega_rad_s, "particles");
  v.vecs("/particles/force_N", p.force_N, "particles");
  v.vecs("/particles/torque_N_m", p.torque_N_m, "particles");

  auto& pair = s.pair_history;
  v.group("/contacts");
  v.group("/contacts/pair");
  v.array("/contacts/pair/id_a", pair.id_a, "pairs");
  v.array("/contacts/pair/id_b", pair.id_b, "pairs");
  v.vecs("/contacts/pair/xi_m", pair.xi_m, "pairs");
  v.vecs("/contacts/pair/warm_start", pair.warm_start, "pairs");
  v.optional_array("/contacts/pair/warm_start_frame", pair.warm_start_frame, "pairs", 6);
  v.optional_array("/contacts/pair/gap_m", pair.gap_m, "pairs", 3);
  v.optional_array("/contacts/pair/image", pair.image, "pairs", 4);
  v.optional_array("/contacts/pair/warm_step", pair.warm_start_step, "pairs", 5);

  auto& wall = s.wall_history;
  v.group("/contacts/wall");
  v.array("/contacts/wall/particle_id", wall.particle_id, "walls");
  v.array("/contacts/wall/wall", wall.wall, "walls");
  v.array("/contacts/wall/triangle", wall.triangle, "walls");
  v.vecs("/contacts/wall/normal", wall.normal, "walls");
  v.vecs("/contacts/wall/xi_m", wall.xi_m, "walls");

  auto& blade = s.blade;
  v.group("/blade");
  v.matrix("/blade/V_m", blade.V_m, "vertices");
  v.matrix("/blade/F", blade.F, "triangles");
  v.matrix("/blade/V_original_m", blade.V_original_m, "vertices");
  v.scalar("/blade/angle_rad", blade.angle_rad);

  auto& tally = s.tally;
  v.group("/tally");
  v.array("/tally/shear_energy_J", tally.shear_energy_J, "triangles");
  v.array("/tally/slip_energy_J", tally.slip_energy_J, "triangles");
  v.array("/tally/normal_impulse_N_s", tally.normal_impulse_N_s, "triangles");
  v.array("/tally/sliding_distance_m", tally.sliding_distance_m, "triangles");
  v.array("/tally/contact_time_s", tally.contact_time_s, "triangles");
  v.array("/tally/contact_steps", tally.contact_steps, "triangles");
  v.array("/tally/contacts_started", tally.contacts_started, "triangles");
  v.array("/tally/shear_block_J", tally.shear_block_J, "triangles");
  v.array("/tally/shear_block_sq_J2", tally.shear_block_sq_J2, "triangles");
  v.scalar("/tally/blocks_done", tally.blocks_done);
  v.optional_scalar("/tally/members", tally.members, 6);
  v.optional_array("/tally/member_shear_m2_J2", tally.member_shear_m2_J2, "triangles", 6);

  auto& series = s.series;
  v.group("/series");
  v.array("/series/time_s", series.time_s, "samples");
  v.array("/series/torque_N_m", series.torque_N_m, "samples");
  v.array("/series/power_W", series.power_W, "samples");

  auto& wear = s.wear;
  v.group("/wear");
  v.scalar("/wear/alpha_m_per_W", wear.alpha_m_per_W);
  v.scalar("/wear/alpha_calibrated", wear.alpha_calibrated);
  v.optional_scalar("/wear/alpha_m3_per_W", wear.alpha_m3_per_W, 7);
  v.optional_scalar("/wear/calibration_triangle", wear.calibration_triangle, 7);
  v.optional_scalar("/wear/calibration_relative_error", wear.calibration_relative_error, 7);
  v.array("/wear/vertex_depth_m", wear.vertex_depth_m, "vertices");
  v.array("/wear/last_depth_m", wear.last_depth_m, "triangles");
  v.group("/wear/history");
  v.array("/wear/history/step", wear.window, "erosions");
  v.array("/wear/history/volume_m3", wear.volume_m3, "erosions");
  v.array("/wear/history/volume_lost_m3", wear.volume_lost_m3, "erosions");
  v.array("/wear/history/expected_loss_m3", wear.expected_loss_m3, "erosions");
  v.array("/wear/history/max_depth_m", wear.max_depth_m, "erosions");
  v.vecs("/wear/history/max_depth_at_m", wear.max_depth_at_m, "erosions");
  v.array("/wear/history/blade_power_W", wear.blade_power_W, "erosions");
  v.array("/wear/history/substeps", wear.substeps, "erosions");
  v.optional_array("/wear/history/max_node_motion_m", wear.max_node_motion_m, "erosions", 7);

  auto& clock = s.clock;
  v.group("/run");
  v.scalar("/run/step_index", clock.windows_done);
  v.scalar("/run/time_s", clock.time_s);
  v.scalar("/run/dt_s", clock.dt_s);
  v.scalar("/run/window_steps_total", clock.window_steps_total);
  v.scalar("/run/window_steps_done", clock.window_steps_done);
  v.scalar("/run/window_start_time_s", clock.window_start_time_s);
  v.scalar("/run/window_start_angle_rad", clock.window_start_angle_rad);
  v.scalar("/run/blade_energy_J", clock.blade_energy_J);
  v.scalar("/run/torque_impulse_N_m_s", clock.torque_impulse_N_m_s);
  v.scalar("/run/rng_state", clock.rng_state);

  auto& cs = s.contact_stats;
  v.group("/contact_stats");
  v.scalar("/contact_stats/evaluated", cs.evaluated);
  v.scalar("/contact_stats/touching", cs.touching);
  v.scalar("/contact_stats/fast_iterations", cs.fast_iterations);
  v.scalar("/contact_stats/fallbacks", cs.fallbacks);
  v.scalar("/contact_stats/failures", cs.failures);
  v.scalar("/contact_stats/worst_residual", cs.worst_residual);

  v.group("/case");
  v.text("/case/text", s.case_text);
}

// How the state was made: read and written, but outside the content hash.
template <class S, class V>
void walk_provenance(S& s, V& v) {
  auto& p = s.provenance;
  v.group("/provenance");
  v.text("/provenance/code_version", p.code_version);
  v.scalar("/provenance/threads", p.threads);
  v.scalar("/provenance/wall_time_s", p.wall_time_s);
  v.text("/provenance/parent_hash", p.parent_hash);
  v.text("/provenance/host", p.host);
  v.text("/provenance/created_utc", p.created_utc);
  v.text("/provenance/command", p.command);
  v.text("/provenance/lineage", p.lineage);
  v.optional_text("/provenance/window_start_key", p.window_start_key, 6);
  v.optional_text("/provenance/members", p.members, 6);
}

// Row counts by tag, with the array that defined each (for the message).
class RowCounts {
 public:
  struct Entry {
    std::size_t rows;
    std::string defined_by;
  };
  const Entry* find(const std::string& tag) const {
    const auto it = counts_.find(tag);
    return it == counts_.end() ? nullptr : &it->second;
  }
  void define(const std::string& tag, std::size_t rows, const std::string& path) {
    counts_.try_emplace(tag, Entry{rows, path});
  }
  static std::string mismatch(const std::string& path, std::size_t rows, const Entry& e) {
    return path + " has " + std::to_string(rows) + " rows, expected " + std::to_string(e.rows) + " (the length of " +
           e.defined_by + ")";
  }

 private:
  std::map<std::string, Entry> counts_;
};

}  // namespace wearstep::checkpoint_io
