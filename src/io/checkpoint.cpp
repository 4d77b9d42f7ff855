// HDF5 checkpoints: the schema of docs/checkpoint.md, written from and read into State.
//
// The schema is listed once (walk_trajectory, walk_provenance); the writer, the reader, the
// size checker and the content hash are visitors over that one list, so they cannot drift.
#include "wearstep/io/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <map>
#include <new>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>

#include "wearstep/core/error.hpp"

namespace wearstep {
namespace {

namespace fs = std::filesystem;

// Arrays at least this long are chunked, shuffled and deflated; smaller ones stay contiguous
// (a filter pipeline costs more than it saves on a few kilobytes).
constexpr hsize_t compress_min_elements = 4096;
constexpr hsize_t chunk_target_elements = hsize_t{1} << 17;  // 1 MiB of float64 per chunk
// Random-looking mantissas barely compress past level 1, so higher levels only cost time.
constexpr unsigned deflate_level = 1;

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

// ---------------------------------------------------------------------------------------------
// Handles and error reporting

// Owns one hid_t and closes it with the matching H5?close, so nothing leaks when we throw.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  // Gives up ownership, for a close whose result must be checked.
  hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }

 private:
  void reset() {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// HDF5 prints its error stack to stderr by default; the library must not print. The silence is
// left in place, not restored: after a damaged file HDF5 keeps a leaked internal object and
// would report it at process exit through the same printer.
void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The file being read or written. A reader refuses the file (CheckpointError); a writer fails
// (Error). Every message is one line that names the file.
struct Io {
  std::string path;
  bool reading = false;
  std::uintmax_t file_bytes = 0;  // size of the file being read, for the size plausibility check

  [[noreturn]] void fail(const std::string& what) const {
    if (reading) throw CheckpointError("cannot read checkpoint '" + path + "': " + what);
    throw Error("cannot write checkpoint '" + path + "': " + what);
  }
  Handle open(hid_t id, Handle::Closer closer, const std::string& what) const {
    if (id < 0) fail(what);
    return Handle(id, closer);
  }
  void check(herr_t rc, const std::string& what) const {
    if (rc < 0) fail(what);
  }
  // Deflate cannot shrink data by more than about 1032:1, so an array claiming more bytes than
  // that multiple of the file is corruption; refusing it avoids a huge allocation.
  hsize_t max_elements(std::size_t element_bytes) const {
    const long double bytes = 1100.0L * static_cast<long double>(file_bytes) + (1 << 20);
    return static_cast<hsize_t>(bytes / static_cast<long double>(element_bytes));
  }
};

std::string errno_message(int err) { return std::error_code(err, std::generic_category()).message(); }

// File types are little-endian IEEE / two's complement; reading also accepts big-endian.
template <class T>
struct Dtype;
template <>
struct Dtype<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t file_be() { return H5T_IEEE_F64BE; }
  static constexpr const char* name = "float64";
};
template <>
struct Dtype<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t file_be() { return H5T_STD_I64BE; }
  static constexpr const char* name = "int64";
};
template <>
struct Dtype<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t file_be() { return H5T_STD_I32BE; }
  static constexpr const char* name = "int32";
};
template <>
struct Dtype<std::uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t file_be() { return H5T_STD_U64BE; }
  static constexpr const char* name = "uint64";
};

std::string describe_type(hid_t type) {
  const std::string bits = std::to_string(8 * H5Tget_size(type));
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + bits;
    case H5T_FLOAT:
      return "float" + bits;
    case H5T_STRING:
      return "string";
    default:
      return "a non-numeric type";
  }
}

// ---------------------------------------------------------------------------------------------
// The schema, listed once. `tag` names a row count shared by several arrays: the first array
// with a tag defines the count, every later one must match it.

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
  v.optional_array("/contacts/pair/gap_m", pair.gap_m, "pairs", 3);
  v.optional_array("/contacts/pair/image", pair.image, "pairs", 4);
  v.optional_array("/contacts/pair/warm_step", pair.warm_step, "pairs", 5);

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

  auto& series = s.series;
  v.group("/series");
  v.array("/series/time_s", series.time_s, "samples");
  v.array("/series/torque_N_m", series.torque_N_m, "samples");
  v.array("/series/power_W", series.power_W, "samples");

  auto& wear = s.wear;
  v.group("/wear");
  v.scalar("/wear/alpha_m_per_W", wear.alpha_m_per_W);
  v.scalar("/wear/alpha_calibrated", wear.alpha_calibrated);
  v.array("/wear/vertex_depth_m", wear.vertex_depth_m, "vertices");
  v.array("/wear/last_depth_m", wear.last_depth_m, "triangles");
  v.group("/wear/history");
  v.array("/wear/history/step", wear.step, "erosions");
  v.array("/wear/history/volume_m3", wear.volume_m3, "erosions");
  v.array("/wear/history/volume_lost_m3", wear.volume_lost_m3, "erosions");
  v.array("/wear/history/expected_loss_m3", wear.expected_loss_m3, "erosions");
  v.array("/wear/history/max_depth_m", wear.max_depth_m, "erosions");
  v.vecs("/wear/history/max_depth_at_m", wear.max_depth_at_m, "erosions");
  v.array("/wear/history/blade_power_W", wear.blade_power_W, "erosions");
  v.array("/wear/history/substeps", wear.substeps, "erosions");

  auto& clock = s.clock;
  v.group("/run");
  v.scalar("/run/step_index", clock.step_index);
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

// ---------------------------------------------------------------------------------------------
// Consistency of a State, shared by writer (refuse to write it) and reader (refuse the file).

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
  void text(const char* path, const std::string& s) {
    if (!problem && s.find('\0') != std::string::npos) problem = std::string(path) + " contains a NUL byte";
  }

 private:
  void see(const char* path, std::size_t rows, const char* tag) {
    if (problem) return;
    if (const RowCounts::Entry* e = counts_.find(tag); e != nullptr && e->rows != rows)
      problem = RowCounts::mismatch(path, rows, *e);
    counts_.define(tag, rows, path);
  }
  RowCounts counts_;
};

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

  const RunClock& clock = s.clock;
  if (clock.step_index < 0) return "/run/step_index is negative";
  if (clock.window_steps_total < 0) return "/run/window_steps_total is negative";
  if (clock.window_steps_done < 0 || clock.window_steps_done > clock.window_steps_total)
    return "/run/window_steps_done " + std::to_string(clock.window_steps_done) + " is outside 0.." +
           std::to_string(clock.window_steps_total);
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Content hash: two 64-bit lanes over one canonical stream of 64-bit words (docs/checkpoint.md).

std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class ContentHasher {
 public:
  ContentHasher() { bytes("wearstep-state-hash-1"); }

  void group(const char*) {}
  template <class T>
  void array(const char* path, const std::vector<T>& v, const char*) {
    bytes(path);
    word(v.size());
    for (const T& x : v) word(bits(x));
  }
  // An all-zero (or absent) optional array is no information: the state of an older file.
  template <class T>
  void optional_array(const char* path, const std::vector<T>& v, const char* tag, int) {
    if (!std::any_of(v.begin(), v.end(), [](const T& x) { return x != zero_of<T>(); })) return;
    if constexpr (is_vec<T>)
      vecs(path, v, tag);
    else
      array(path, v, tag);
  }
  template <class E>
  void vecs(const char* path, const std::vector<E>& v, const char*) {
    bytes(path);
    word(v.size());
    for (const E& x : v)
      for (int c = 0; c < E::RowsAtCompileTime; ++c) word(bits(x[c]));
  }
  template <class M>
  void matrix(const char* path, const M& m, const char*) {
    bytes(path);
    word(static_cast<std::uint64_t>(m.rows()));
    word(3);
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < 3; ++c) word(bits(m(r, c)));
  }
  template <class T>
  void scalar(const char* path, const T& x) {
    bytes(path);
    word(bits(x));
  }
  void text(const char* path, const std::string& s) {
    bytes(path);
    bytes(s);
  }

  std::string hex() const {
    const std::uint64_t lanes[2] = {fnv_, splitmix64_mix(mix_ ^ words_)};
    static constexpr char digits[] = "0123456789abcdef";
    std::string out;
    for (const std::uint64_t lane : lanes)
      for (int shift = 60; shift >= 0; shift -= 4) out += digits[(lane >> shift) & 0xf];
    return out;
  }

 private:
  // Doubles by bit pattern (so -0.0, NaN payloads count); integers sign-extended to 64 bits.
  static std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }
  static std::uint64_t bits(std::int64_t x) { return static_cast<std::uint64_t>(x); }
  static std::uint64_t bits(std::int32_t x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(x)); }
  static std::uint64_t bits(std::uint64_t x) { return x; }

  void word(std::uint64_t w) {
    for (int i = 0; i < 8; ++i) {  // FNV-1a 64 over the word's little-endian bytes
      fnv_ ^= (w >> (8 * i)) & 0xffu;
      fnv_ *= 0x100000001b3ULL;
    }
    mix_ = splitmix64_mix(mix_ ^ w) + 0x9e3779b97f4a7c15ULL;
    ++words_;
  }
  // Length, then the bytes packed little-endian into words, the last one zero-padded.
  void bytes(std::string_view s) {
    word(s.size());
    for (std::size_t i = 0; i < s.size(); i += 8) {
      std::uint64_t w = 0;
      for (std::size_t j = 0; j < 8 && i + j < s.size(); ++j)
        w |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[i + j])) << (8 * j);
      word(w);
    }
  }

  std::uint64_t fnv_ = 0xcbf29ce484222325ULL;
  std::uint64_t mix_ = 0;
  std::uint64_t words_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Writing

Handle fixed_string_type(const Io& io, std::size_t bytes) {
  Handle type = io.open(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
  io.check(H5Tset_size(type.get(), bytes), "cannot size a string type");
  io.check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "cannot set string padding");
  io.check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot set string character set");
  return type;
}

// Fixed-length, NUL-padded scalar string; an empty string is one NUL (HDF5 has no size 0).
void write_text(const Io& io, hid_t loc, const char* name, const std::string& text, bool attribute) {
  const std::string buffer = text.empty() ? std::string(1, '\0') : text;
  const Handle type = fixed_string_type(io, buffer.size());
  const Handle space = io.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
  if (attribute) {
    const Handle a = io.open(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                             std::string("cannot create attribute ") + name);
    io.check(H5Awrite(a.get(), type.get(), buffer.data()), std::string("cannot write attribute ") + name);
  } else {
    const Handle d = io.open(H5Dcreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             H5Dclose, std::string("cannot create dataset ") + name);
    io.check(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
             std::string("cannot write dataset ") + name);
  }
}

bool deflate_available() { return H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0; }

// Writes a chunked dataset with the shuffle and deflate filters by compressing its chunks in
// parallel (HDF5 runs a filter pipeline on one thread) and handing them to H5Dwrite_chunk: each
// chunk is shuffled by element size, the edge chunk padded with zeros (the fill value), then
// deflated as a zlib stream, which HDF5's deflate filter (and any HDF5 reader) decodes as usual.
// The stream uses zlib's run-length strategy: on shuffled doubles it compresses as well as the
// default matcher at level 1 and about twice as fast (measured on a case-3 bed). Chunks are
// compressed independently, so the file does not depend on the thread count. Little-endian
// hosts only (memory order = file order).
template <class T>
void write_chunks_in_parallel(const Io& io, hid_t dataset, const char* name, const T* data, hsize_t rows,
                              hsize_t width, hsize_t chunk_rows) {
  const hsize_t n_chunks = (rows + chunk_rows - 1) / chunk_rows;
  const std::size_t elem = sizeof(T);
  const std::size_t chunk_elements = static_cast<std::size_t>(chunk_rows * width);
  const std::size_t chunk_bytes = chunk_elements * elem;
  std::vector<std::vector<unsigned char>> packed(static_cast<std::size_t>(n_chunks));
  int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(max : failed)
  for (hsize_t c = 0; c < n_chunks; ++c) {
    const hsize_t r0 = c * chunk_rows;
    const std::size_t valid = static_cast<std::size_t>(std::min(chunk_rows, rows - r0) * width);
    const auto* src = reinterpret_cast<const unsigned char*>(data + r0 * width);
    std::vector<unsigned char> shuffled(chunk_bytes, 0);
    for (std::size_t i = 0; i < valid; ++i)
      for (std::size_t b = 0; b < elem; ++b) shuffled[b * chunk_elements + i] = src[i * elem + b];
    std::vector<unsigned char>& out = packed[static_cast<std::size_t>(c)];
    z_stream z{};
    if (deflateInit2(&z, static_cast<int>(deflate_level), Z_DEFLATED, 15, 8, Z_RLE) != Z_OK) {
      failed = 1;
      continue;
    }
    out.resize(deflateBound(&z, static_cast<uLong>(chunk_bytes)));
    z.next_in = shuffled.data();
    z.avail_in = static_cast<uInt>(chunk_bytes);
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(out.size());
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) failed = 1;
    out.resize(out.size() - z.avail_out);
    deflateEnd(&z);
  }
  if (failed) io.fail(std::string("cannot compress dataset ") + name + " (zlib failed)");
  for (hsize_t c = 0; c < n_chunks; ++c) {
    const hsize_t offset[2] = {c * chunk_rows, 0};
    const std::vector<unsigned char>& out = packed[static_cast<std::size_t>(c)];
    io.check(H5Dwrite_chunk(dataset, H5P_DEFAULT, 0, offset, out.size(), out.data()),
             std::string("cannot write a chunk of dataset ") + name);
  }
}

// rows x cols array (cols == 0: 1-D of length rows). Zero rows is a valid, empty dataset.
template <class T>
void write_array(const Io& io, hid_t file, const char* name, const T* data, hsize_t rows, hsize_t cols) {
  const int rank = cols == 0 ? 1 : 2;
  const hsize_t width = std::max<hsize_t>(cols, 1);
  const hsize_t dims[2] = {rows, width};
  const Handle space =
      io.open(H5Screate_simple(rank, dims, nullptr), H5Sclose, std::string("cannot create dataspace for ") + name);
  const Handle dcpl = io.open(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "cannot create dataset properties");
  const hsize_t elements = rows * width;
  const bool compressed = elements >= compress_min_elements && deflate_available();
  const hsize_t chunk[2] = {std::min(rows, std::max<hsize_t>(1, chunk_target_elements / width)), width};
  if (compressed) {
    io.check(H5Pset_chunk(dcpl.get(), rank, chunk), std::string("cannot set chunking for ") + name);
    // Shuffle groups the exponent bytes of neighbouring values, which is what deflate can shrink.
    io.check(H5Pset_shuffle(dcpl.get()), std::string("cannot set shuffle for ") + name);
    io.check(H5Pset_deflate(dcpl.get(), deflate_level), std::string("cannot set deflate for ") + name);
  }
  const Handle d = io.open(H5Dcreate2(file, name, Dtype<T>::file(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                           H5Dclose, std::string("cannot create dataset ") + name);
  if (compressed && std::endian::native == std::endian::little)
    write_chunks_in_parallel(io, d.get(), name, data, rows, width, chunk[0]);
  else if (elements > 0)
    io.check(H5Dwrite(d.get(), Dtype<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
             std::string("cannot write dataset ") + name);
}

class Writer {
 public:
  Writer(const Io& io, hid_t file) : io_(io), file_(file) {}

  void group(const char* path) {
    io_.open(H5Gcreate2(file_, path, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
             std::string("cannot create group ") + path);
  }
  template <class T>
  void array(const char* path, const std::vector<T>& v, const char* tag) {
    rows_[tag] = v.size();
    write_array(io_, file_, path, v.data(), v.size(), 0);
  }
  // Written in full (zeros when the state leaves it empty), so a file always has it.
  template <class T>
  void optional_array(const char* path, const std::vector<T>& v, const char* tag, int) {
    const std::vector<T> zeros(v.empty() ? rows_[tag] : 0, zero_of<T>());
    const std::vector<T>& out = v.empty() ? zeros : v;
    if constexpr (is_vec<T>)
      vecs(path, out, tag);
    else
      array(path, out, tag);
  }
  template <class E>
  void vecs(const char* path, const std::vector<E>& v, const char* tag) {
    rows_[tag] = v.size();
    constexpr int n = E::RowsAtCompileTime;
    std::vector<double> flat(n * v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int c = 0; c < n; ++c) flat[n * i + static_cast<std::size_t>(c)] = v[i][c];
    write_array(io_, file_, path, flat.data(), v.size(), n);
  }
  template <class M>
  void matrix(const char* path, const M& m, const char*) {  // row-major, so data() is the n x 3 layout
    write_array(io_, file_, path, m.data(), static_cast<hsize_t>(m.rows()), 3);
  }
  template <class T>
  void scalar(const char* path, const T& value) {
    const Handle space = io_.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
    const Handle d =
        io_.open(H5Dcreate2(file_, path, Dtype<T>::file(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, std::string("cannot create dataset ") + path);
    io_.check(H5Dwrite(d.get(), Dtype<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &value),
              std::string("cannot write dataset ") + path);
  }
  void text(const char* path, const std::string& s) { write_text(io_, file_, path, s, false); }

 private:
  const Io& io_;
  hid_t file_;
  std::map<std::string, std::size_t> rows_;  // rows of each tag written so far
};

Handle file_access_properties(const Io& io) {
  Handle fapl = io.open(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access properties");
  // Strong close: closing the file closes anything still open in it, so it is really closed.
  io.check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "cannot set the file close degree");
  // The 1.10 file format checksums every metadata block, so HDF5 rejects a damaged header
  // instead of parsing it (the older default format has no checksums). Readable by HDF5 >= 1.10.
  io.check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110), "cannot set the file format version");
#if H5_VERSION_GE(1, 10, 7)
  // Keep locking, but do not fail on file systems that do not support it (some NFS mounts).
  io.check(H5Pset_file_locking(fapl.get(), true, true), "cannot set file locking");
#endif
  return fapl;
}

void write_file(const Io& io, const std::string& temp_path, const State& s, const std::string& content_hash) {
  const Handle fapl = file_access_properties(io);
  Handle file = io.open(H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                        "cannot create temporary file '" + temp_path + "'");
  write_text(io, file.get(), "format", checkpoint_format_name, true);
  {
    const std::int32_t version = checkpoint_format_version;
    const Handle space = io.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
    const Handle a =
        io.open(H5Acreate2(file.get(), "format_version", H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "cannot create attribute format_version");
    io.check(H5Awrite(a.get(), H5T_NATIVE_INT32, &version), "cannot write attribute format_version");
  }
  write_text(io, file.get(), "content_hash", content_hash, true);
  Writer writer(io, file.get());
  walk_trajectory(s, writer);
  walk_provenance(s, writer);
  io.check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush temporary file '" + temp_path + "'");
  // Closing is where HDF5 writes the last metadata, so its result matters.
  io.check(H5Fclose(file.release()), "cannot close temporary file '" + temp_path + "'");
}

void sync_to_disk(const Io& io, const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) io.fail("cannot reopen temporary file '" + path + "': " + errno_message(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) io.fail("cannot flush temporary file '" + path + "' to disk: " + errno_message(err));
}

// Best effort: makes the rename durable; some file systems cannot fsync a directory.
void sync_directory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string exists_message(const std::string& path) {
  return "checkpoint '" + path + "' exists; use --force to overwrite";
}

void publish(const Io& io, const std::string& temp_path, const std::string& path, bool overwrite) {
  if (!overwrite) {
    // link() refuses an existing target, so a file that appeared while we wrote survives.
    if (::link(temp_path.c_str(), path.c_str()) == 0) {
      ::unlink(temp_path.c_str());
      return;
    }
    if (errno == EEXIST) throw Error(exists_message(path));
    // No hard links on this file system: fall back to rename (the check above still held).
  }
  if (std::rename(temp_path.c_str(), path.c_str()) != 0)
    io.fail("cannot rename '" + temp_path + "' onto it: " + errno_message(errno));
}

// ---------------------------------------------------------------------------------------------
// Reading

// A dataset or an attribute: the two places HDF5 keeps values, read through one interface.
struct Holder {
  Handle handle;
  bool attribute = false;
  std::string label;  // "dataset /particles/x_m" or "attribute format"
};

Handle type_of(const Io& io, const Holder& h) {
  return io.open(h.attribute ? H5Aget_type(h.handle.get()) : H5Dget_type(h.handle.get()), H5Tclose,
                 "cannot read the type of " + h.label);
}
Handle space_of(const Io& io, const Holder& h) {
  return io.open(h.attribute ? H5Aget_space(h.handle.get()) : H5Dget_space(h.handle.get()), H5Sclose,
                 "cannot read the shape of " + h.label);
}
void read_into(const Io& io, const Holder& h, hid_t mem_type, void* buffer) {
  const herr_t rc = h.attribute ? H5Aread(h.handle.get(), mem_type, buffer)
                                : H5Dread(h.handle.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
  io.check(rc, "cannot read " + h.label + " (corrupted or truncated)");
}

void require_scalar(const Io& io, const Holder& h) {
  const Handle space = space_of(io, h);
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) io.fail(h.label + " is not a scalar");
}

template <class T>
void require_type(const Io& io, const Holder& h) {
  const Handle type = type_of(io, h);
  if (H5Tequal(type.get(), Dtype<T>::file()) <= 0 && H5Tequal(type.get(), Dtype<T>::file_be()) <= 0)
    io.fail(h.label + " has type " + describe_type(type.get()) + ", expected " + Dtype<T>::name);
}

Holder open_attribute(const Io& io, hid_t file, const char* name) {
  const std::string label = std::string("attribute ") + name;
  return Holder{io.open(H5Aopen(file, name, H5P_DEFAULT), H5Aclose, "cannot open " + label), true, label};
}

// H5Lexists needs every parent to exist, so the path is checked one component at a time.
Holder open_dataset(const Io& io, hid_t file, const std::string& path) {
  const std::string label = "dataset " + path;
  for (std::size_t slash = path.find('/', 1); slash != std::string::npos; slash = path.find('/', slash + 1))
    if (H5Lexists(file, path.substr(0, slash).c_str(), H5P_DEFAULT) <= 0)
      io.fail("group " + path.substr(0, slash) + " missing");
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) io.fail(label + " missing");
  return Holder{
      io.open(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, label + " is not a dataset or cannot be opened"),
      false, label};
}

// Fixed-length (what we write) or variable-length (what h5py writes by default) scalar string.
std::string read_text(const Io& io, const Holder& h) {
  const Handle type = type_of(io, h);
  if (H5Tget_class(type.get()) != H5T_STRING)
    io.fail(h.label + " has type " + describe_type(type.get()) + ", expected string");
  require_scalar(io, h);
  const H5T_cset_t cset = H5Tget_cset(type.get());  // HDF5 does not convert between character sets
  const htri_t variable = H5Tis_variable_str(type.get());
  if (variable < 0 || cset < 0) io.fail("cannot read the type of " + h.label);
  Handle mem = io.open(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
  io.check(H5Tset_cset(mem.get(), cset), "cannot set string character set");
  if (variable > 0) {
    io.check(H5Tset_size(mem.get(), H5T_VARIABLE), "cannot size a string type");
    char* p = nullptr;
    read_into(io, h, mem.get(), &p);
    std::string out = p != nullptr ? std::string(p) : std::string();
    H5free_memory(p);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > io.max_elements(1)) io.fail(h.label + " has an implausible string length");
  io.check(H5Tset_size(mem.get(), size), "cannot size a string type");
  io.check(H5Tset_strpad(mem.get(), H5T_STR_NULLPAD), "cannot set string padding");
  std::string out(size, '\0');
  read_into(io, h, mem.get(), out.data());
  out.resize(out.find('\0') == std::string::npos ? size : out.find('\0'));
  return out;
}

class Reader {
 public:
  Reader(const Io& io, hid_t file, int version) : io_(io), file_(file), version_(version) {}

  void group(const char* path) {
    if (H5Lexists(file_, path, H5P_DEFAULT) <= 0) io_.fail(std::string("group ") + path + " missing");
    io_.open(H5Gopen2(file_, path, H5P_DEFAULT), H5Gclose, std::string(path) + " is not a group");
  }
  template <class T>
  void array(const char* path, std::vector<T>& out, const char* tag) {
    out = read_flat<T>(path, 0, tag);
  }
  // Absent from files older than format `since`: zeros, one per row of the tag.
  template <class T>
  void optional_array(const char* path, std::vector<T>& out, const char* tag, int since) {
    if (version_ >= since) {
      if constexpr (is_vec<T>)
        vecs(path, out, tag);
      else
        array(path, out, tag);
      return;
    }
    const RowCounts::Entry* e = counts_.find(tag);
    out.assign(e ? static_cast<std::size_t>(e->rows) : 0, zero_of<T>());
  }
  template <class E>
  void vecs(const char* path, std::vector<E>& out, const char* tag) {
    constexpr int n = E::RowsAtCompileTime;
    const std::vector<double> flat = read_flat<double>(path, n, tag);
    out.resize(flat.size() / n);
    for (std::size_t i = 0; i < out.size(); ++i)
      for (int c = 0; c < n; ++c) out[i][c] = flat[n * i + static_cast<std::size_t>(c)];
  }
  template <class M>
  void matrix(const char* path, M& out, const char* tag) {
    const std::vector<typename M::Scalar> flat = read_flat<typename M::Scalar>(path, 3, tag);
    out.resize(static_cast<Eigen::Index>(flat.size() / 3), 3);
    std::copy(flat.begin(), flat.end(), out.data());
  }
  template <class T>
  void scalar(const char* path, T& out) {
    const Holder h = open_dataset(io_, file_, path);
    require_type<T>(io_, h);
    require_scalar(io_, h);
    read_into(io_, h, Dtype<T>::mem(), &out);
  }
  void text(const char* path, std::string& out) { out = read_text(io_, open_dataset(io_, file_, path)); }

 private:
  // rows x cols (cols == 0: 1-D), flattened row-major; rows must agree with the tag's count.
  template <class T>
  std::vector<T> read_flat(const char* path, hsize_t cols, const char* tag) {
    const Holder h = open_dataset(io_, file_, path);
    require_type<T>(io_, h);
    const int rank = cols == 0 ? 1 : 2;
    hsize_t dims[2] = {0, 0};
    {
      const Handle space = space_of(io_, h);
      const int ndims = H5Sget_simple_extent_ndims(space.get());
      if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE || ndims != rank)
        io_.fail(h.label + " has rank " + std::to_string(std::max(ndims, 0)) + ", expected " + std::to_string(rank) +
                 (rank == 2 ? " (n x 3)" : ""));
      io_.check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), "cannot read the shape of " + h.label);
    }
    if (rank == 2 && dims[1] != cols)
      io_.fail(h.label + " has " + std::to_string(dims[1]) + " columns, expected " + std::to_string(cols));
    const hsize_t rows = dims[0];
    if (const RowCounts::Entry* e = counts_.find(tag); e != nullptr && e->rows != rows)
      io_.fail("dataset " + RowCounts::mismatch(path, rows, *e));
    const hsize_t width = std::max<hsize_t>(cols, 1);
    if (rows > io_.max_elements(sizeof(T)) / width)
      io_.fail(h.label + " claims " + std::to_string(rows) + " rows, more than the file can hold");
    counts_.define(tag, rows, path);
    std::vector<T> out(rows * width);
    if (!out.empty()) read_into(io_, h, Dtype<T>::mem(), out.data());
    return out;
  }

  const Io& io_;
  hid_t file_;
  int version_;
  RowCounts counts_;
};

// Name and version first: nothing else in a foreign or newer file is trusted.
int check_format(const Io& io, hid_t file) {
  if (H5Aexists(file, "format") <= 0) io.fail("not a wearstep checkpoint (format attribute missing)");
  const Holder format = open_attribute(io, file, "format");
  {
    const Handle type = type_of(io, format);
    if (H5Tget_class(type.get()) != H5T_STRING) io.fail("not a wearstep checkpoint (format attribute is not a string)");
  }
  if (const std::string name = read_text(io, format); name != checkpoint_format_name)
    io.fail("not a wearstep checkpoint (format is '" + name + "', expected '" + checkpoint_format_name + "')");

  if (H5Aexists(file, "format_version") <= 0) io.fail("format_version attribute missing");
  const Holder version_attr = open_attribute(io, file, "format_version");
  {
    const Handle type = type_of(io, version_attr);
    if (H5Tget_class(type.get()) != H5T_INTEGER) io.fail("format_version attribute is not an integer");
  }
  require_scalar(io, version_attr);
  std::int64_t version = 0;  // any integer type converts; out-of-range values clamp, still refused
  read_into(io, version_attr, H5T_NATIVE_INT64, &version);
  const std::string supported = std::to_string(checkpoint_format_version);
  if (version > checkpoint_format_version)
    io.fail("format version " + std::to_string(version) + " is newer than this program supports (" + supported + ")");
  if (version < checkpoint_format_oldest_readable)
    io.fail("format version " + std::to_string(version) + " is not supported (this program reads versions " +
            std::to_string(checkpoint_format_oldest_readable) + " to " + supported + ")");
  return static_cast<int>(version);
}

State read_file(const Io& io) {
  const Handle fapl = file_access_properties(io);
  const Handle file =
      io.open(H5Fopen(io.path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, "not an HDF5 file or truncated");
  const int version = check_format(io, file.get());
  State s;
  Reader reader(io, file.get(), version);
  walk_trajectory(s, reader);
  walk_provenance(s, reader);
  if (const auto problem = find_inconsistency(s)) io.fail(*problem);
  // Absent only if someone removed it after editing the file by hand (docs/checkpoint.md).
  if (H5Aexists(file.get(), "content_hash") > 0) {
    const std::string stored = read_text(io, open_attribute(io, file.get(), "content_hash"));
    if (stored != state_content_hash(s))
      io.fail("content hash mismatch: the data were altered or corrupted after writing");
  }
  return s;
}

}  // namespace

void write_checkpoint(const std::string& path, const State& state, bool overwrite) {
  std::error_code ec;
  if (!overwrite && fs::exists(fs::symlink_status(path, ec))) throw Error(exists_message(path));
  const Io io{path, false, 0};
  if (const auto problem = find_inconsistency(state)) io.fail("inconsistent state: " + *problem);
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) io.fail("directory '" + parent.string() + "' does not exist");

  const std::string content_hash = state_content_hash(state);
  const std::string temp_path = path + ".tmp." + std::to_string(::getpid());
  silence_hdf5_errors();
  try {
    write_file(io, temp_path, state, content_hash);
    sync_to_disk(io, temp_path);
    publish(io, temp_path, path, overwrite);
  } catch (...) {
    fs::remove(temp_path, ec);
    throw;
  }
  sync_directory(parent);
}

State read_checkpoint(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error("cannot read checkpoint '" + path + "': no such file");
  if (!fs::is_regular_file(status)) throw Error("cannot read checkpoint '" + path + "': not a regular file");
  if (::access(path.c_str(), R_OK) != 0) throw Error("cannot read checkpoint '" + path + "': " + errno_message(errno));
  const Io io{path, true, fs::file_size(path, ec)};
  if (ec) throw Error("cannot read checkpoint '" + path + "': " + ec.message());

  silence_hdf5_errors();
  try {
    return read_file(io);
  } catch (const std::bad_alloc&) {
    io.fail("out of memory while reading (corrupted sizes?)");
  } catch (const std::length_error&) {
    io.fail("an array is too large to read (corrupted sizes?)");
  }
}

std::string state_content_hash(const State& state) {
  ContentHasher hasher;
  walk_trajectory(state, hasher);
  return hasher.hex();
}

}  // namespace wearstep
