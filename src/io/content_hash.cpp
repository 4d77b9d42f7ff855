// Content hash of a State: two 64-bit lanes over one canonical stream of 64-bit words
// (docs/checkpoint.md), fed by a walk over the trajectory part of the schema.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "checkpoint_schema.hpp"
#include "wearstep/io/checkpoint.hpp"

namespace wearstep {
namespace {

using checkpoint_io::is_vec;
using checkpoint_io::zero_of;

std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class ContentHasher {
 public:
  explicit ContentHasher(std::string_view tag = "wearstep-state-hash-1") { bytes(tag); }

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
  template <class T>
  void optional_scalar(const char* path, const T& x, int) {
    if (x != T{}) scalar(path, x);
  }
  void text(const char* path, const std::string& s) {
    bytes(path);
    bytes(s);
  }
  void optional_text(const char* path, const std::string& s, int) {
    if (!s.empty()) text(path, s);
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

// The content hasher with the particle velocities left out and the case's window length
// blanked: what fork --seed and a shorter member window change.
class WindowStartHasher : public ContentHasher {
 public:
  WindowStartHasher() : ContentHasher("wearstep-window-start-key-1") {}
  template <class E>
  void vecs(const char* path, const std::vector<E>& v, const char* tag) {
    if (std::string_view(path) != "/particles/v_m_s") ContentHasher::vecs(path, v, tag);
  }
  void text(const char* path, const std::string& s) {
    if (std::string_view(path) != "/case/text") return ContentHasher::text(path, s);
    // case_to_ini writes one "key = value" line per key; "window_revolutions" is time's alone.
    std::string kept;
    std::size_t start = 0;
    while (start < s.size()) {
      std::size_t end = s.find('\n', start);
      end = end == std::string::npos ? s.size() : end + 1;
      const std::string_view line(s.data() + start, end - start);
      if (!line.starts_with("window_revolutions")) kept += line;
      start = end;
    }
    ContentHasher::text(path, kept);
  }
};

}  // namespace

std::string state_content_hash(const State& state) {
  ContentHasher hasher;
  checkpoint_io::walk_trajectory(state, hasher);
  return hasher.hex();
}

std::string window_start_key(const State& state) {
  WindowStartHasher hasher;
  checkpoint_io::walk_trajectory(state, hasher);
  return hasher.hex();
}

}  // namespace wearstep
