// Consistency of a State: the row counts of the schema, then what the engine relies on.
#include "state_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <vector>

#include "checkpoint_schema.hpp"

namespace wearstep::checkpoint_io {
namespace {

// Arrays sharing a tag have the same length; strings hold no NUL (they are stored NUL-padded).
class SizeChecker {
 public:
  std::optional<std::string> problem;

  void group(const char*) {}
  template <class T>
  void array(const char* path, const std::vector<T>& v, const char* tag) {
    see(path, v.size(), tag);
  }
  template <class E>
  void vecs(const char* path, const std::vector<E>& v, const char* tag) {
    see(path, v.size(), tag);
  }
  // Added in a later format: empty (all zero) or one row per tagged row.
  template <class T>
  void optional_array(const char* path, const std::vector<T>& v, const char* tag, int) {
    if (!v.empty()) see(path, v.size(), tag);
  }
  template <class M>
  void matrix(const char* path, const M& m, const char* tag) {
    see(path, static_cast<std::size_t>(m.rows()), tag);
  }
  template <class T>
  void scalar(const char*, const T&) {}
  template <class T>
  void optional_scalar(const char*, const T&, int) {}
  void text(const char* path, const std::string& s) {
    if (!problem && s.find('\0') != std::string::npos) problem = std::string(path) + " contains a NUL byte";
  }
  void optional_text(const char* path, const std::string& s, int) { text(path, s); }

 private:
  void see(const char* path, std::size_t rows, const char* tag) {
    if (problem) return;
    if (const RowCounts::Entry* e = counts_.find(tag); e != nullptr && e->rows != rows)
      problem = RowCounts::mismatch(path, rows, *e);
    counts_.define(tag, rows, path);
  }
  RowCounts counts_;
};

}  // namespace

std::optional<std::string> find_inconsistency(const State& s) {
  SizeChecker sizes;
  walk_trajectory(s, sizes);
  walk_provenance(s, sizes);
  if (sizes.problem) return sizes.problem;

  const auto row = [](std::size_t k) { return " row " + std::to_string(k); };
  const ParticleArrays& p = s.particles;
  const std::size_t n = p.size();
  // In this version id[i] == i; other unique ids are accepted, at the cost of a sorted copy.
  bool identity = true;
  for (std::size_t i = 0; i < n && identity; ++i) identity = p.id[i] == static_cast<std::int64_t>(i);
  std::vector<std::int64_t> sorted_ids;
  if (!identity) {
    sorted_ids = p.id;
    std::sort(sorted_ids.begin(), sorted_ids.end());
    if (const auto dup = std::adjacent_find(sorted_ids.begin(), sorted_ids.end()); dup != sorted_ids.end())
      return "/particles/id holds particle id " + std::to_string(*dup) + " twice";
  }
  const auto known = [&](std::int64_t id) {
    if (identity) return id >= 0 && id < static_cast<std::int64_t>(n);
    return std::binary_search(sorted_ids.begin(), sorted_ids.end(), id);
  };

  for (std::size_t i = 0; i < n; ++i) {
    const Vec4& sh = p.shape[i];
    if (!(sh[0] > 0.0 && sh[1] > 0.0 && sh[2] > 0.0 && std::isfinite(sh[0] + sh[1] + sh[2]) && sh[3] >= 2.0 &&
          sh[3] <= 1000.0))
      return "/particles/shape" + row(i) + " is not a valid super-quadric (a, b, c > 0, 2 <= m <= 1000)";
    if (!(std::abs(p.orientation[i].squaredNorm() - 1.0) < 1e-9))
      return "/particles/orientation" + row(i) + " is not a unit quaternion";
    if (!(p.inertia_kg_m2[i].minCoeff() > 0.0))
      return "/particles/inertia_kg_m2" + row(i) + " is not positive";
  }

  const PairHistory& ph = s.pair_history;
  for (std::size_t k = 0; k < ph.size(); ++k) {
    const std::int64_t a = ph.id_a[k], b = ph.id_b[k];
    if (!known(a) || !known(b))
      return "/contacts/pair" + row(k) + " names particle " + std::to_string(known(a) ? b : a) +
             ", which does not exist";
    const std::int32_t img = k < ph.image.size() ? ph.image[k] : 0;
    if (img != 0 && img != 1) return "/contacts/pair/image" + row(k) + " is " + std::to_string(img) + ", not 0 or 1";
    const std::int32_t frame = k < ph.warm_start_frame.size() ? ph.warm_start_frame[k] : 0;
    if (frame != 0 && frame != 1)
      return "/contacts/pair/warm_start_frame" + row(k) + " is " + std::to_string(frame) + ", not 0 or 1";
    if (img == 0 ? a >= b : a > b)
      return "/contacts/pair" + row(k) + " has id_a " + (img == 0 ? ">=" : ">") + " id_b (" + std::to_string(a) +
             ", " + std::to_string(b) + ")";
    // The engine merges the history with its sorted neighbour list, so order is part of the data.
    if (k > 0 && std::tuple(ph.id_a[k - 1], ph.id_b[k - 1], k - 1 < ph.image.size() ? ph.image[k - 1] : 0) >=
                     std::tuple(a, b, img))
      return "/contacts/pair is not strictly sorted by (id_a, id_b, image) at" + row(k);
  }

  const WallHistory& wh = s.wall_history;
  const auto n_triangles = static_cast<std::int64_t>(s.blade.F.rows());
  for (std::size_t k = 0; k < wh.size(); ++k) {
    if (!known(wh.particle_id[k]))
      return "/contacts/wall" + row(k) + " names particle " + std::to_string(wh.particle_id[k]) +
             ", which does not exist";
    const std::int32_t kind = wh.wall[k], tri = wh.triangle[k];
    if (kind == static_cast<std::int32_t>(WallKind::blade)) {
      if (tri < 0 || tri >= n_triangles)
        return "/contacts/wall" + row(k) + " names blade triangle " + std::to_string(tri) + " of " +
               std::to_string(n_triangles);
    } else if (kind == static_cast<std::int32_t>(WallKind::floor) ||
               kind == static_cast<std::int32_t>(WallKind::cylinder)) {
      if (tri != -1)
        return "/contacts/wall" + row(k) + " is a floor/cylinder contact with triangle " + std::to_string(tri) +
               ", expected -1";
    } else {
      return "/contacts/wall" + row(k) + " has wall kind " + std::to_string(kind) + ", expected 0, 1 or 2";
    }
  }

  const auto n_vertices = static_cast<std::int64_t>(s.blade.V_m.rows());
  for (Eigen::Index f = 0; f < s.blade.F.rows(); ++f)
    for (Eigen::Index c = 0; c < 3; ++c)
      if (const std::int32_t vi = s.blade.F(f, c); vi < 0 || vi >= n_vertices)
        return "/blade/F face " + std::to_string(f) + " has vertex index " + std::to_string(vi) + ", the mesh has " +
               std::to_string(n_vertices) + " vertices";

  if (s.tally.members < 0 || s.tally.members == 1)
    return "/tally/members is " + std::to_string(s.tally.members) + ", expected 0 (one window's own tally) or 2 or more";

  const RunClock& clock = s.clock;
  if (clock.windows_done < 0) return "/run/step_index is negative";
  if (clock.window_steps_total < 0) return "/run/window_steps_total is negative";
  if (clock.window_steps_done < 0 || clock.window_steps_done > clock.window_steps_total)
    return "/run/window_steps_done " + std::to_string(clock.window_steps_done) + " is outside 0.." +
           std::to_string(clock.window_steps_total);
  return std::nullopt;
}

}  // namespace wearstep::checkpoint_io
