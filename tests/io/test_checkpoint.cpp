// Checkpoint round trips, the content hash, atomic writes, and refusal of damaged files.
#include <hdf5.h>
#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "wearstep/core/error.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/state/state.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using wearstep::CheckpointError;
using wearstep::State;
using wearstep::Vec3;
using wearstep::Vec4;

namespace {

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() / ("wearstep-ckpt-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(counter++) + "-" + std::to_string(std::random_device{}()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::set<std::string> entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.insert(e.path().filename().string());
    return names;
  }

 private:
  fs::path path_;
};

// Closes an HDF5 handle the test opened itself.
struct H5Id {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5Id() {
    if (id >= 0) close(id);
  }
};

State make_state(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto vec = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  State s;
  s.case_text = "[bowl]\ndiameter_m = 0.3\n\n[init]\nseed = " + std::to_string(seed) + "\n";

  const std::size_t n = 5;
  auto& p = s.particles;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = static_cast<std::int64_t>(i);
    p.radius_m[i] = 0.001 + 0.001 * std::abs(u(rng));
    p.mass_kg[i] = u(rng);
    p.inertia_kg_m2[i] = (vec().cwiseAbs() + Vec3::Constant(0.1)) * 1e-9;
    p.shape[i] = Vec4(1e-3 + 1e-4 * std::abs(u(rng)), 8e-4, 6e-4, 2.0 + 3.0 * std::abs(u(rng)));
    p.orientation[i] = Vec4(u(rng), u(rng), u(rng), u(rng)).normalized();
    p.x_m[i] = vec();
    p.v_m_s[i] = vec();
    p.omega_rad_s[i] = vec();
    p.force_N[i] = vec();
    p.torque_N_m[i] = vec();
  }
  // Bit patterns a careless writer or comparison would lose.
  p.force_N[0] = Vec3(-0.0, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::infinity());
  p.torque_N_m[1].x() = std::bit_cast<double>(std::uint64_t{0x7ff8dead0000beefULL});  // NaN with a payload

  s.pair_history.id_a = {0, 0, 2};
  s.pair_history.id_b = {1, 4, 3};
  s.pair_history.xi_m = {vec(), vec(), vec()};
  s.pair_history.warm_start = {vec().normalized(), Vec3::Zero(), vec().normalized()};
  s.pair_history.warm_start_frame = {1, 0, 0};
  s.pair_history.warm_start_step = {1e-4 * vec(), Vec3::Zero(), Vec3::Zero()};
  s.contact_stats = wearstep::ContactStats{12345, 678, 9012, 34, 5, 1.5e-9};

  using wearstep::WallKind;
  auto& w = s.wall_history;
  w.particle_id = {0, 1, 1, 3};
  w.wall = {static_cast<std::int32_t>(WallKind::floor), static_cast<std::int32_t>(WallKind::blade),
            static_cast<std::int32_t>(WallKind::blade), static_cast<std::int32_t>(WallKind::cylinder)};
  w.triangle = {-1, 2, 0, -1};
  w.normal = {Vec3::UnitZ(), vec(), vec(), vec()};
  w.xi_m = {vec(), vec(), vec(), vec()};

  s.blade.V_m.resize(4, 3);
  for (int r = 0; r < 4; ++r) s.blade.V_m.row(r) = vec().transpose();
  s.blade.F.resize(4, 3);
  s.blade.F << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  s.blade.V_original_m = s.blade.V_m;
  s.blade.V_original_m(2, 1) += 1e-6;
  s.blade.angle_rad = u(rng);

  s.tally.resize(4);
  for (std::size_t t = 0; t < 4; ++t) {
    s.tally.shear_energy_J[t] = u(rng);
    s.tally.slip_energy_J[t] = u(rng);
    s.tally.normal_impulse_N_s[t] = u(rng);
    s.tally.sliding_distance_m[t] = u(rng);
    s.tally.contact_time_s[t] = u(rng);
    s.tally.contact_steps[t] = static_cast<std::int64_t>(rng() >> 2);
    s.tally.contacts_started[t] = static_cast<std::int64_t>(t * 7);
    s.tally.shear_block_J[t] = u(rng);
    s.tally.shear_block_sq_J2[t] = u(rng);
  }
  s.tally.blocks_done = 7;
  s.tally.members = 3;
  s.tally.member_shear_m2_J2.assign(s.tally.shear_energy_J.size(), 0.0);
  for (double& x : s.tally.member_shear_m2_J2) x = std::abs(u(rng));

  s.wear.alpha_m_per_W = u(rng);
  s.wear.alpha_calibrated = 1;
  s.wear.vertex_depth_m = {u(rng), u(rng), u(rng), u(rng)};
  s.wear.last_depth_m = {u(rng), u(rng), u(rng), u(rng)};
  for (int k = 0; k < 3; ++k) {
    s.wear.window.push_back(k + 1);
    s.wear.volume_m3.push_back(u(rng));
    s.wear.volume_lost_m3.push_back(u(rng));
    s.wear.expected_loss_m3.push_back(u(rng));
    s.wear.max_depth_m.push_back(u(rng));
    s.wear.max_depth_at_m.push_back(vec());
    s.wear.blade_power_W.push_back(u(rng));
    s.wear.substeps.push_back(k + 2);
  }

  for (int k = 0; k < 6; ++k) {
    s.series.time_s.push_back(1e-3 * k);
    s.series.torque_N_m.push_back(u(rng));
    s.series.power_W.push_back(u(rng));
  }

  s.clock.windows_done = 3;
  s.clock.time_s = 1.25 + u(rng);
  s.clock.dt_s = 1e-5;
  s.clock.window_steps_total = 1000;
  s.clock.window_steps_done = 250;
  s.clock.window_start_time_s = 1.0;
  s.clock.window_start_angle_rad = u(rng);
  s.clock.blade_energy_J = u(rng);
  s.clock.torque_impulse_N_m_s = u(rng);
  s.clock.rng_state = rng() | (std::uint64_t{1} << 63);  // the top bit survives as uint64

  s.provenance.code_version = "0.1.0";
  s.provenance.threads = 4;
  s.provenance.wall_time_s = 12.5;
  s.provenance.parent_hash = "0123456789abcdef0123456789abcdef";
  s.provenance.host = "test-host";
  s.provenance.created_utc = "2024-01-02T03:04:05Z";
  s.provenance.command = "wearstep step --in a.h5 --out b.h5";
  s.provenance.window_start_key = "00112233445566778899aabbccddeeff";
  s.provenance.members = "aa wearstep flow a.h5 -o m1.h5\nbb wearstep flow b.h5 -o m2.h5\n";
  return s;
}

// Bitwise equality: NaN payloads and -0.0 count.
bool same_bytes(const void* a, const void* b, std::size_t bytes) { return bytes == 0 || std::memcmp(a, b, bytes) == 0; }
template <class T>
bool same(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && same_bytes(a.data(), b.data(), a.size() * sizeof(T));
}
bool same(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same_bytes(a[i].data(), b[i].data(), 3 * sizeof(double))) return false;
  return true;
}
template <class M>
bool same_matrix(const M& a, const M& b) {
  return a.rows() == b.rows() &&
         same_bytes(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(typename M::Scalar));
}
bool same_double(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

void require_same(const State& a, const State& b) {
  CHECK(a.case_text == b.case_text);
  CHECK(same(a.particles.id, b.particles.id));
  CHECK(same(a.particles.radius_m, b.particles.radius_m));
  CHECK(same(a.particles.mass_kg, b.particles.mass_kg));
  CHECK(same(a.particles.inertia_kg_m2, b.particles.inertia_kg_m2));
  CHECK(same(a.particles.shape, b.particles.shape));
  CHECK(same(a.particles.orientation, b.particles.orientation));
  CHECK(same(a.pair_history.warm_start, b.pair_history.warm_start));
  CHECK(same(a.pair_history.warm_start_frame, b.pair_history.warm_start_frame));
  CHECK(same(a.pair_history.warm_start_step, b.pair_history.warm_start_step));
  CHECK(a.contact_stats.evaluated == b.contact_stats.evaluated);
  CHECK(a.contact_stats.failures == b.contact_stats.failures);
  CHECK(same_double(a.contact_stats.worst_residual, b.contact_stats.worst_residual));
  CHECK(same(a.particles.x_m, b.particles.x_m));
  CHECK(same(a.particles.v_m_s, b.particles.v_m_s));
  CHECK(same(a.particles.omega_rad_s, b.particles.omega_rad_s));
  CHECK(same(a.particles.force_N, b.particles.force_N));
  CHECK(same(a.particles.torque_N_m, b.particles.torque_N_m));
  CHECK(same(a.pair_history.id_a, b.pair_history.id_a));
  CHECK(same(a.pair_history.id_b, b.pair_history.id_b));
  CHECK(same(a.pair_history.xi_m, b.pair_history.xi_m));
  CHECK(same(a.wall_history.particle_id, b.wall_history.particle_id));
  CHECK(same(a.wall_history.wall, b.wall_history.wall));
  CHECK(same(a.wall_history.triangle, b.wall_history.triangle));
  CHECK(same(a.wall_history.normal, b.wall_history.normal));
  CHECK(same(a.wall_history.xi_m, b.wall_history.xi_m));
  CHECK(same_matrix(a.blade.V_m, b.blade.V_m));
  CHECK(same_matrix(a.blade.F, b.blade.F));
  CHECK(same_matrix(a.blade.V_original_m, b.blade.V_original_m));
  CHECK(same_double(a.blade.angle_rad, b.blade.angle_rad));
  CHECK(same(a.tally.shear_energy_J, b.tally.shear_energy_J));
  CHECK(same(a.tally.slip_energy_J, b.tally.slip_energy_J));
  CHECK(same(a.tally.normal_impulse_N_s, b.tally.normal_impulse_N_s));
  CHECK(same(a.tally.sliding_distance_m, b.tally.sliding_distance_m));
  CHECK(same(a.tally.contact_time_s, b.tally.contact_time_s));
  CHECK(same(a.tally.contact_steps, b.tally.contact_steps));
  CHECK(same(a.tally.contacts_started, b.tally.contacts_started));
  CHECK(same(a.tally.shear_block_J, b.tally.shear_block_J));
  CHECK(same(a.tally.shear_block_sq_J2, b.tally.shear_block_sq_J2));
  CHECK(a.tally.blocks_done == b.tally.blocks_done);
  CHECK(a.tally.members == b.tally.members);
  CHECK(same(a.tally.member_shear_m2_J2, b.tally.member_shear_m2_J2));
  CHECK(same_double(a.wear.alpha_m_per_W, b.wear.alpha_m_per_W));
  CHECK(a.wear.alpha_calibrated == b.wear.alpha_calibrated);
  CHECK(same(a.wear.vertex_depth_m, b.wear.vertex_depth_m));
  CHECK(same(a.wear.last_depth_m, b.wear.last_depth_m));
  CHECK(same(a.wear.window, b.wear.window));
  CHECK(same(a.wear.volume_lost_m3, b.wear.volume_lost_m3));
  CHECK(same(a.wear.max_depth_at_m, b.wear.max_depth_at_m));
  CHECK(same(a.wear.substeps, b.wear.substeps));
  CHECK(same(a.series.time_s, b.series.time_s));
  CHECK(same(a.series.torque_N_m, b.series.torque_N_m));
  CHECK(same(a.series.power_W, b.series.power_W));
  CHECK(a.clock.windows_done == b.clock.windows_done);
  CHECK(same_double(a.clock.time_s, b.clock.time_s));
  CHECK(same_double(a.clock.dt_s, b.clock.dt_s));
  CHECK(a.clock.window_steps_total == b.clock.window_steps_total);
  CHECK(a.clock.window_steps_done == b.clock.window_steps_done);
  CHECK(same_double(a.clock.window_start_time_s, b.clock.window_start_time_s));
  CHECK(same_double(a.clock.window_start_angle_rad, b.clock.window_start_angle_rad));
  CHECK(same_double(a.clock.blade_energy_J, b.clock.blade_energy_J));
  CHECK(same_double(a.clock.torque_impulse_N_m_s, b.clock.torque_impulse_N_m_s));
  CHECK(a.clock.rng_state == b.clock.rng_state);
  CHECK(a.provenance.code_version == b.provenance.code_version);
  CHECK(a.provenance.threads == b.provenance.threads);
  CHECK(same_double(a.provenance.wall_time_s, b.provenance.wall_time_s));
  CHECK(a.provenance.parent_hash == b.provenance.parent_hash);
  CHECK(a.provenance.host == b.provenance.host);
  CHECK(a.provenance.created_utc == b.provenance.created_utc);
  CHECK(a.provenance.command == b.provenance.command);
  CHECK(a.provenance.window_start_key == b.provenance.window_start_key);
  CHECK(a.provenance.members == b.provenance.members);
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message of the exception of type E that `f` throws (fails the test if none is thrown).
template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  FAIL("no exception thrown");
  return {};
}

std::string read_error(const std::string& path) {
  return message_of<CheckpointError>([&] { (void)wearstep::read_checkpoint(path); });
}

// Replaces a dataset by a float64 one of the given shape.
void replace_f64_dataset(const std::string& file, const char* name, const std::vector<hsize_t>& dims) {
  const H5Id f{H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  REQUIRE(H5Ldelete(f.id, name, H5P_DEFAULT) >= 0);
  const H5Id space{H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose};
  const H5Id d{H5Dcreate2(f.id, name, H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  REQUIRE(d.id >= 0);
  hsize_t elements = 1;
  for (const hsize_t n : dims) elements *= n;
  const std::vector<double> data(elements, 0.5);
  REQUIRE(H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0);
}

}  // namespace

// What a writer before format 6 had none of: the ensemble entries, cleared.
State without_ensemble(State s) {
  s.tally.members = 0;
  s.tally.member_shear_m2_J2.clear();
  s.provenance.window_start_key.clear();
  s.provenance.members.clear();
  return s;
}

TEST_CASE("checkpoint round trip is bit exact and keeps the content hash", "[checkpoint]") {
  const TempDir dir;
  const State original = make_state(42);
  const std::string path = dir.file("step-003.h5");
  wearstep::write_checkpoint(path, original, false);
  const std::string bytes_before = file_bytes(path);

  const State back = wearstep::read_checkpoint(path);
  require_same(original, back);
  CHECK(wearstep::state_content_hash(back) == wearstep::state_content_hash(original));
  CHECK(file_bytes(path) == bytes_before);  // reading never modifies the input
  CHECK(dir.entries() == std::set<std::string>{"step-003.h5"});

  // A second round trip writes the same content (the hash does not depend on the file).
  const std::string again = dir.file("again.h5");
  wearstep::write_checkpoint(again, back, false);
  require_same(original, wearstep::read_checkpoint(again));
}

TEST_CASE("content hash sees every trajectory field and ignores provenance", "[checkpoint]") {
  const State base = make_state(7);
  const std::string h0 = wearstep::state_content_hash(base);
  CHECK(h0.size() == 32);
  CHECK(h0.find_first_not_of("0123456789abcdef") == std::string::npos);
  CHECK(wearstep::state_content_hash(make_state(7)) == h0);

  SECTION("provenance alone does not change it") {
    State s = base;
    s.provenance.code_version = "9.9.9";
    s.provenance.threads = 64;
    s.provenance.wall_time_s = 1e6;
    s.provenance.parent_hash = "";
    s.provenance.host = "elsewhere";
    s.provenance.created_utc = "2030-01-01T00:00:00Z";
    s.provenance.command = "other";
    s.provenance.window_start_key = "";
    s.provenance.members = "x";
    CHECK(wearstep::state_content_hash(s) == h0);
  }

  SECTION("one ulp in one coordinate changes it, as does any other field") {
    const auto ulp = [](double& x) { x = std::nextafter(x, std::numeric_limits<double>::infinity()); };
    std::vector<State> variants(16, base);
    ulp(variants[0].particles.x_m[2].y());
    variants[1].case_text += " ";
    variants[2].clock.rng_state ^= 1;
    variants[3].tally.contact_steps[0] += 1;
    std::swap(variants[4].blade.F(1, 0), variants[4].blade.F(1, 1));
    ulp(variants[5].blade.V_original_m(0, 0));
    ulp(variants[6].series.power_W.back());
    variants[7].clock.window_steps_done += 1;
    std::swap(variants[8].series.time_s, variants[8].series.torque_N_m);  // same numbers, other field
    variants[9].particles.force_N[0].x() = 0.0;                           // -0.0 -> +0.0
    variants[10].wall_history.xi_m[3].z() *= 2.0;
    ulp(variants[11].blade.angle_rad);
    ulp(variants[12].pair_history.warm_start_step[0].x());
    variants[13].pair_history.warm_start_frame[2] = 1;  // the same normal, kept in the other body's frame
    variants[14].tally.members = 4;
    ulp(variants[15].tally.member_shear_m2_J2[1]);
    std::set<std::string> hashes{h0};
    for (std::size_t k = 0; k < variants.size(); ++k) {
      INFO("variant " << k);
      CHECK(hashes.insert(wearstep::state_content_hash(variants[k])).second);
    }
  }
}

TEST_CASE("the window-start key ignores velocities and the window length, and sees the rest", "[checkpoint]") {
  State base = make_state(11);
  base.case_text += "\n[time]\nwindow_revolutions = 2\nwarmup_revolutions = 1\n";
  const std::string k0 = wearstep::window_start_key(base);
  CHECK(k0.size() == 32);
  CHECK(k0 != wearstep::state_content_hash(base));
  State seeded = base;  // what fork --seed and --set time.window_revolutions change
  seeded.particles.v_m_s[1].x() += 1e-9;
  seeded.case_text.replace(seeded.case_text.find("window_revolutions = 2"), 22, "window_revolutions = 0.5");
  seeded.provenance.command = "wearstep fork --seed 3";
  CHECK(wearstep::window_start_key(seeded) == k0);
  CHECK(wearstep::state_content_hash(seeded) != wearstep::state_content_hash(base));
  std::vector<State> others(5, base);
  others[4].case_text.replace(others[4].case_text.find("warmup_revolutions = 1"), 22, "warmup_revolutions = 2");
  others[0].particles.x_m[1].x() += 1e-9;
  others[1].case_text += "friction = 0.3\n";
  others[2].clock.windows_done += 1;
  others[3].blade.V_m(0, 2) += 1e-9;
  for (std::size_t k = 0; k < others.size(); ++k) {
    INFO("variant " << k);
    CHECK(wearstep::window_start_key(others[k]) != k0);
  }
}

TEST_CASE("a version 5 file reads as the tally of one window with no recorded window start", "[checkpoint]") {
  const TempDir dir;
  const std::string path = dir.file("v5.h5");
  // A version 5 writer had none of these; all zero or empty, the content hash does not see them
  // (nor warm-start frames: its warm starts in a's frame here, unit length).
  State s = without_ensemble(make_state(12));
  for (std::int32_t& frame : s.pair_history.warm_start_frame) frame = 0;
  wearstep::write_checkpoint(path, s, false);
  {
    const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
    for (const char* name : {"/tally/members", "/tally/member_shear_m2_J2", "/provenance/window_start_key",
                             "/provenance/members", "/contacts/pair/warm_start_frame"})
      REQUIRE(H5Ldelete(f.id, name, H5P_DEFAULT) >= 0);
    const H5Id a{H5Aopen(f.id, "format_version", H5P_DEFAULT), H5Aclose};
    const int v5 = 5;
    REQUIRE(H5Awrite(a.id, H5T_NATIVE_INT, &v5) >= 0);
  }
  const State back = wearstep::read_checkpoint(path);
  CHECK(back.tally.members == 0);
  CHECK(back.tally.member_shear_m2_J2 == std::vector<double>(s.tally.shear_energy_J.size(), 0.0));
  CHECK(back.provenance.window_start_key.empty());
  CHECK(back.provenance.members.empty());
  CHECK(wearstep::state_content_hash(back) == wearstep::state_content_hash(s));
  // The same file claiming version 6 lacks what version 6 has.
  {
    const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
    const H5Id a{H5Aopen(f.id, "format_version", H5P_DEFAULT), H5Aclose};
    const int v6 = 6;
    REQUIRE(H5Awrite(a.id, H5T_NATIVE_INT, &v6) >= 0);
  }
  CHECK_THAT(read_error(path), Contains("dataset /") && Contains(" missing"));
}

TEST_CASE("checkpoint with empty histories, series and blade round trips", "[checkpoint]") {
  const TempDir dir;
  SECTION("particles but no contacts or series") {
    State s = make_state(3);
    s.pair_history = {};
    s.wall_history = {};
    s.series = {};
    wearstep::write_checkpoint(dir.file("a.h5"), s, false);
    const State back = wearstep::read_checkpoint(dir.file("a.h5"));
    require_same(s, back);
    CHECK(back.pair_history.size() == 0);
    CHECK(back.series.time_s.empty());
  }
  SECTION("a default State: nothing at all") {
    const State s;
    wearstep::write_checkpoint(dir.file("b.h5"), s, false);
    const State back = wearstep::read_checkpoint(dir.file("b.h5"));
    require_same(s, back);
    CHECK(back.particles.size() == 0);
    CHECK(back.blade.F.rows() == 0);
    CHECK(wearstep::state_content_hash(back) == wearstep::state_content_hash(s));
  }
}

TEST_CASE("checkpoint of many particles is chunked, compact and exact", "[checkpoint]") {
  const TempDir dir;
  State s = make_state(11);
  const std::size_t n = 50000;  // more than one chunk per n x 3 dataset
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  s.particles.resize(n);
  s.pair_history = {};
  s.wall_history = {};
  for (std::size_t i = 0; i < n; ++i) {
    s.particles.id[i] = static_cast<std::int64_t>(i);
    s.particles.radius_m[i] = 0.002;
    s.particles.mass_kg[i] = 1e-4;
    s.particles.inertia_kg_m2[i] = Vec3::Constant(1.6e-10);
    s.particles.shape[i] = Vec4(0.002, 0.002, 0.002, 2.0);
    s.particles.x_m[i] = Vec3(u(rng), u(rng), 0.15 + u(rng));
    s.particles.v_m_s[i] = Vec3(u(rng), u(rng), u(rng));
  }
  const std::string path = dir.file("big.h5");
  wearstep::write_checkpoint(path, s, false);
  const double bytes_per_particle = static_cast<double>(fs::file_size(path)) / static_cast<double>(n);
  INFO("bytes per particle: " << bytes_per_particle);
  CHECK(bytes_per_particle < 400.0);
  const State back = wearstep::read_checkpoint(path);
  require_same(s, back);
  // The writer deflates the chunks itself, in parallel: the stored chunks must not depend on
  // the thread count (compared byte for byte, with their filter masks), and must be compressed.
  // (The whole files are not compared: HDF5 stamps objects with their creation time.)
  struct Stored {
    std::vector<std::string> chunks;  // raw bytes as stored, one per chunk, filter mask in front
    hsize_t bytes = 0;
  };
  const auto stored = [](const std::string& file, const char* dataset) {
    Stored out;
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    out.bytes = H5Dget_storage_size(d);
    hsize_t n_chunks = 0;
    REQUIRE(H5Dget_num_chunks(d, space, &n_chunks) >= 0);
    for (hsize_t k = 0; k < n_chunks; ++k) {
      hsize_t offset[2] = {0, 0}, size = 0;
      unsigned mask = 0;
      haddr_t address = 0;
      REQUIRE(H5Dget_chunk_info(d, space, k, offset, &mask, &address, &size) >= 0);
      std::string bytes(sizeof(std::uint32_t) + size, '\0');
      std::uint32_t filters = 0;
      REQUIRE(H5Dread_chunk(d, H5P_DEFAULT, offset, &filters, bytes.data() + sizeof filters) >= 0);
      std::memcpy(bytes.data(), &filters, sizeof filters);
      out.chunks.push_back(std::move(bytes));
    }
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
    return out;
  };
  const int threads = omp_get_max_threads();
  omp_set_num_threads(threads > 1 ? 1 : 2);
  const std::string other = dir.file("big-other-threads.h5");
  wearstep::write_checkpoint(other, s, false);
  omp_set_num_threads(threads);
  for (const char* name : {"/particles/x_m", "/particles/v_m_s", "/particles/id", "/particles/radius_m"}) {
    INFO(name);
    const Stored a = stored(path, name), b = stored(other, name);
    CHECK(a.chunks.size() >= (std::strcmp(name, "/particles/x_m") == 0 ? 2u : 1u));  // x_m: work to split
    CHECK(a.chunks == b.chunks);
    CHECK(a.bytes < static_cast<hsize_t>(n) * 24);  // compressed: x_m has 24 bytes a row raw
  }
  require_same(s, wearstep::read_checkpoint(other));
}

TEST_CASE("checkpoint write is atomic and refuses to overwrite without permission", "[checkpoint]") {
  const TempDir dir;
  const State a = make_state(1), b = make_state(2);
  const std::string path = dir.file("step-001.h5");
  wearstep::write_checkpoint(path, a, false);
  const std::string bytes_a = file_bytes(path);

  const std::string msg = message_of<wearstep::Error>([&] { wearstep::write_checkpoint(path, b, false); });
  CHECK_THAT(msg, Contains("exists; use --force to overwrite"));
  CHECK_THAT(msg, Contains(path));
  CHECK(file_bytes(path) == bytes_a);
  CHECK(dir.entries() == std::set<std::string>{"step-001.h5"});

  wearstep::write_checkpoint(path, b, true);
  CHECK(wearstep::state_content_hash(wearstep::read_checkpoint(path)) == wearstep::state_content_hash(b));
  CHECK(dir.entries() == std::set<std::string>{"step-001.h5"});

  SECTION("a failure after the temporary file was written leaves no temporary file") {
    // A non-empty directory in the way: the data are written, then the rename fails.
    const std::string blocked = dir.file("blocked.h5");
    fs::create_directories(fs::path(blocked) / "inside");
    const std::string m = message_of<wearstep::Error>([&] { wearstep::write_checkpoint(blocked, a, true); });
    CHECK_THAT(m, Contains("blocked.h5"));
    CHECK(dir.entries() == std::set<std::string>{"step-001.h5", "blocked.h5"});
  }
  SECTION("an inconsistent state is refused before any file is created") {
    State bad = a;
    bad.particles.v_m_s.pop_back();
    const std::string m =
        message_of<wearstep::Error>([&] { wearstep::write_checkpoint(dir.file("bad.h5"), bad, false); });
    CHECK_THAT(m, Contains("/particles/v_m_s has 4 rows, expected 5"));
    CHECK(dir.entries() == std::set<std::string>{"step-001.h5"});
  }
  SECTION("a missing directory is reported") {
    const std::string m =
        message_of<wearstep::Error>([&] { wearstep::write_checkpoint(dir.file("no/such/dir/x.h5"), a, false); });
    CHECK_THAT(m, Contains("does not exist"));
  }
}

TEST_CASE("truncated checkpoint is refused with a message naming the file", "[checkpoint]") {
  const TempDir dir;
  const std::string good = dir.file("good.h5");
  wearstep::write_checkpoint(good, make_state(5), false);
  const auto size = fs::file_size(good);
  for (const auto keep : {size / 2, size / 10, size - size / 10, size - 1}) {
    INFO("kept " << keep << " of " << size << " bytes");
    const std::string cut = dir.file("cut.h5");
    fs::copy_file(good, cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, keep);
    const std::string msg = read_error(cut);
    CHECK_THAT(msg, Contains(cut));
    CHECK_THAT(msg, Contains("not an HDF5 file or truncated"));
  }
}

TEST_CASE("foreign, newer and missing files are refused clearly", "[checkpoint]") {
  const TempDir dir;

  SECTION("random bytes") {
    const std::string path = dir.file("noise.h5");
    std::mt19937 rng(9);
    std::string noise(4096, '\0');
    for (char& c : noise) c = static_cast<char>(rng() & 0xff);
    std::ofstream(path, std::ios::binary) << noise;
    const std::string msg = read_error(path);
    CHECK_THAT(msg, Contains(path));
    CHECK_THAT(msg, Contains("not an HDF5 file or truncated"));
  }
  SECTION("an HDF5 file without the format attribute") {
    const std::string path = dir.file("foreign.h5");
    {
      const H5Id f{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
      REQUIRE(f.id >= 0);
      const H5Id g{H5Gcreate2(f.id, "/particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose};
      REQUIRE(g.id >= 0);
    }
    CHECK_THAT(read_error(path), Contains("not a wearstep checkpoint (format attribute missing)"));
  }
  SECTION("an HDF5 file with another format name") {
    const std::string path = dir.file("other.h5");
    {
      const H5Id f{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
      const H5Id type{H5Tcopy(H5T_C_S1), H5Tclose};
      REQUIRE(H5Tset_size(type.id, 5) >= 0);
      const H5Id space{H5Screate(H5S_SCALAR), H5Sclose};
      const H5Id a{H5Acreate2(f.id, "format", type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
      REQUIRE(H5Awrite(a.id, type.id, "other") >= 0);
    }
    CHECK_THAT(read_error(path), Contains("not a wearstep checkpoint (format is 'other'"));
  }
  SECTION("a newer format version") {
    const std::string path = dir.file("newer.h5");
    wearstep::write_checkpoint(path, make_state(6), false);
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      const H5Id a{H5Aopen(f.id, "format_version", H5P_DEFAULT), H5Aclose};
      REQUIRE(a.id >= 0);
      const int newer = wearstep::checkpoint_format_version + 1;
      REQUIRE(H5Awrite(a.id, H5T_NATIVE_INT, &newer) >= 0);
    }
    const std::string msg = read_error(path);
    CHECK_THAT(msg, Contains("format version " + std::to_string(wearstep::checkpoint_format_version + 1) +
                             " is newer than this program supports (" +
                             std::to_string(wearstep::checkpoint_format_version) + ")"));
    CHECK_THAT(msg, Contains(path));
  }
  SECTION("a version 4 file: no warm-start steps, read as zeros") {
    const std::string path = dir.file("v4.h5");
    State s = without_ensemble(make_state(6));
    // A version 4 writer had no steps (all-zero optional data are left out of the content hash,
    // so the file's hash still holds without the dataset).
    // nor frames (its warm starts in a's frame here: unit length).
    for (Vec3& w : s.pair_history.warm_start_step) w = Vec3::Zero();
    for (std::int32_t& frame : s.pair_history.warm_start_frame) frame = 0;
    wearstep::write_checkpoint(path, s, false);
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      REQUIRE(H5Ldelete(f.id, "/contacts/pair/warm_step", H5P_DEFAULT) >= 0);
      REQUIRE(H5Ldelete(f.id, "/contacts/pair/warm_start_frame", H5P_DEFAULT) >= 0);
      const H5Id a{H5Aopen(f.id, "format_version", H5P_DEFAULT), H5Aclose};
      const int v4 = 4;
      REQUIRE(H5Awrite(a.id, H5T_NATIVE_INT, &v4) >= 0);
    }
    const State back = wearstep::read_checkpoint(path);
    REQUIRE(back.pair_history.warm_start_step.size() == s.pair_history.size());
    for (const Vec3& w : back.pair_history.warm_start_step) CHECK(w == Vec3::Zero());
    CHECK(same(back.pair_history.warm_start, s.pair_history.warm_start));
  }
  SECTION("a version 5 file: warm starts in b's frame marked by length 2, read as unit and frame 1") {
    const std::string path = dir.file("v5.h5");
    State s = without_ensemble(make_state(6));
    // As a version 5 writer stored this state: no frame dataset, b's frame as length 2, the step
    // at the same scale (its content hash covered these numbers).
    State v5 = s;
    v5.pair_history.warm_start_frame.assign(v5.pair_history.size(), 0);
    for (std::size_t k = 0; k < s.pair_history.size(); ++k) {
      if (s.pair_history.warm_start_frame[k] != 1) continue;
      v5.pair_history.warm_start[k] *= 2.0;
      v5.pair_history.warm_start_step[k] *= 2.0;
    }
    wearstep::write_checkpoint(path, v5, false);
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      REQUIRE(H5Lexists(f.id, "/contacts/pair/warm_start_frame", H5P_DEFAULT) > 0);
      REQUIRE(H5Ldelete(f.id, "/contacts/pair/warm_start_frame", H5P_DEFAULT) >= 0);
      const H5Id a{H5Aopen(f.id, "format_version", H5P_DEFAULT), H5Aclose};
      const int v = 5;
      REQUIRE(H5Awrite(a.id, H5T_NATIVE_INT, &v) >= 0);
    }
    const State back = wearstep::read_checkpoint(path);
    CHECK(same(back.pair_history.warm_start, s.pair_history.warm_start));
    CHECK(same(back.pair_history.warm_start_step, s.pair_history.warm_start_step));
    CHECK(same(back.pair_history.warm_start_frame, s.pair_history.warm_start_frame));
  }
  SECTION("a warm-start frame other than 0 or 1") {
    const std::string path = dir.file("frame.h5");
    State s = make_state(6);
    s.pair_history.warm_start_frame[1] = 2;
    const std::string msg = message_of<wearstep::Error>([&] { wearstep::write_checkpoint(path, s, false); });
    CHECK_THAT(msg, Contains("/contacts/pair/warm_start_frame row 1 is 2, not 0 or 1"));
  }
  SECTION("a nonexistent path") {
    const std::string path = dir.file("absent.h5");
    const std::string msg = message_of<wearstep::Error>([&] { (void)wearstep::read_checkpoint(path); });
    CHECK_THAT(msg, Contains(path));
    CHECK_THAT(msg, Contains("no such file"));
  }
}

TEST_CASE("checkpoint with a damaged dataset is refused", "[checkpoint]") {
  const TempDir dir;
  const std::string path = dir.file("damaged.h5");
  wearstep::write_checkpoint(path, make_state(8), false);

  SECTION("wrong length") {
    replace_f64_dataset(path, "/particles/v_m_s", {4, 3});
    CHECK_THAT(read_error(path),
               Contains("dataset /particles/v_m_s has 4 rows, expected 5 (the length of /particles/id)"));
  }
  SECTION("wrong column count") {
    replace_f64_dataset(path, "/contacts/wall/normal", {4, 2});
    CHECK_THAT(read_error(path), Contains("dataset /contacts/wall/normal has 2 columns, expected 3"));
  }
  SECTION("tally length disagrees with the mesh") {
    replace_f64_dataset(path, "/tally/slip_energy_J", {3});
    CHECK_THAT(read_error(path),
               Contains("dataset /tally/slip_energy_J has 3 rows, expected 4 (the length of /blade/F)"));
  }
  SECTION("wrong rank") {
    replace_f64_dataset(path, "/series/power_W", {6, 1});
    CHECK_THAT(read_error(path), Contains("dataset /series/power_W has rank 2, expected 1"));
  }
  SECTION("missing dataset") {
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      REQUIRE(H5Ldelete(f.id, "/particles/x_m", H5P_DEFAULT) >= 0);
    }
    CHECK_THAT(read_error(path), Contains("dataset /particles/x_m missing"));
  }
  SECTION("wrong type") {
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      REQUIRE(H5Ldelete(f.id, "/particles/mass_kg", H5P_DEFAULT) >= 0);
      const hsize_t dims[1] = {5};
      const H5Id space{H5Screate_simple(1, dims, nullptr), H5Sclose};
      const H5Id d{
          H5Dcreate2(f.id, "/particles/mass_kg", H5T_IEEE_F32LE, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
          H5Dclose};
      REQUIRE(d.id >= 0);
    }
    CHECK_THAT(read_error(path), Contains("dataset /particles/mass_kg has type float32, expected float64"));
  }
  SECTION("face index out of range") {
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      const H5Id d{H5Dopen2(f.id, "/blade/F", H5P_DEFAULT), H5Dclose};
      const std::int32_t faces[12] = {0, 2, 1, 0, 1, 3, 1, 2, 99, 0, 3, 2};
      REQUIRE(H5Dwrite(d.id, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, faces) >= 0);
    }
    CHECK_THAT(read_error(path), Contains("/blade/F face 2 has vertex index 99"));
  }
  SECTION("a string rewritten as variable-length, as h5py writes it, is still read") {
    const State original = wearstep::read_checkpoint(path);
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      REQUIRE(H5Ldelete(f.id, "/case/text", H5P_DEFAULT) >= 0);
      const H5Id type{H5Tcopy(H5T_C_S1), H5Tclose};
      REQUIRE(H5Tset_size(type.id, H5T_VARIABLE) >= 0);
      REQUIRE(H5Tset_cset(type.id, H5T_CSET_UTF8) >= 0);
      const H5Id space{H5Screate(H5S_SCALAR), H5Sclose};
      const H5Id d{H5Dcreate2(f.id, "/case/text", type.id, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
      const char* text = original.case_text.c_str();
      REQUIRE(H5Dwrite(d.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text) >= 0);
    }
    CHECK(wearstep::read_checkpoint(path).case_text == original.case_text);
  }
  SECTION("a value altered after writing") {
    {
      const H5Id f{H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
      const H5Id d{H5Dopen2(f.id, "/run/time_s", H5P_DEFAULT), H5Dclose};
      const double other = 99.0;
      REQUIRE(H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &other) >= 0);
    }
    CHECK_THAT(read_error(path), Contains("content hash mismatch"));
  }
}
