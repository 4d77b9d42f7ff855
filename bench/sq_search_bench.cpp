// Super-quadric pair search benchmark: times superquadric_pair_contact on the pairs of a
// checkpoint, with the warm starts stored there, as the engine's next step would search them.
//
//   build/wearstep_sq_search_bench CHECKPOINT.h5 [REPEATS=7] [RESULTS.bin] [--plain]
//
// The pairs are the checkpoint's pair histories (every pair whose bounding spheres overlapped
// at the last step), searched once where they are stored (for this build's own warm starts),
// then moved one time step ahead (x + v dt, turned by omega dt) if their bounding spheres
// still overlap; pairs the engine would skip on a
// certified gap are searched too, so this is the narrow phase alone, at the tolerances of the
// run's case. As in the engine, a pair that touched at both steps starts from its warm start
// moved on by its last change (extrapolated_warm_start); --plain starts every search from the
// last warm start alone (the engine before 2026-12-18). Prints the mean time per search (best
// of REPEATS passes: the machine is noisy), the touching fraction, Newton iterations per
// search, and how far the touching searches' overlaps lie above a reference searched to a
// tolerance of 1e-15 (the lower of the answers from both starts: f at any normal bounds the
// overlap from above).
//
// RESULTS.bin compares two builds: if the file does not exist the overlaps and normals are
// written to it; if it does, they are compared with it (same pairs, same order): bit-identical
// count, verdicts that differ, and the largest overlap and normal differences of pairs that
// touch in both, relative to the pair's smallest half-extent.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "wearstep/contact/superquadric_contact.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/physics/rotation.hpp"
#include "wearstep/sim/scene.hpp"
#include "wearstep/state/state.hpp"

using namespace wearstep;

namespace {

struct Search {
  SuperQuadric A, B;
  Vec3 xA, xB;
  WarmStart warm;
  Vec3 step = Vec3::Zero();  // the stored warm-start step (zero with --plain, or if warm changed frame)
  Eigen::Matrix3d RA, RB;
  WarmStart start() const { return extrapolated_warm_start(warm, step); }
};

// The search as the engine does it (from the extrapolated start), or with other options and,
// if given, another start.
ShapeContact search(const Search& x, const ShapeContactOptions& o, const WarmStart* other_start = nullptr) {
  const WarmStart start = x.start();
  const WarmStart* from = other_start ? other_start : (x.warm.empty() ? nullptr : &start);
  return superquadric_pair_contact(x.A, x.xA, x.RA, x.B, x.xB, x.RB, o, from);
}

double smallest_half_extent(const Search& s) {
  return std::min({s.A.a_m, s.A.b_m, s.A.c_m, s.B.a_m, s.B.b_m, s.B.c_m});
}

}  // namespace

int main(int argc, char** argv) {
  bool plain = false;
  {
    int kept = 1;
    for (int i = 1; i < argc; ++i) {
      if (std::string(argv[i]) == "--plain")
        plain = true;
      else
        argv[kept++] = argv[i];
    }
    argc = kept;
  }
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") {
    std::FILE* out = argc < 2 ? stderr : stdout;
    std::fprintf(out, "usage: %s CHECKPOINT.h5 [REPEATS=7] [RESULTS.bin] [--plain]\n", argv[0]);
    std::fprintf(out,
                 "Times the super-quadric pair search alone on the checkpoint's pairs, one time step ahead,\n"
                 "with this build's own warm starts (best of REPEATS passes; touching and separated apart),\n"
                 "and measures the touching searches' overlap error against a search to tolerance 1e-15.\n"
                 "RESULTS.bin: written if missing, else compared with (another build's answers).\n"
                 "--plain: start from the last warm start alone, not extrapolated by its last change.\n");
    return argc < 2 ? 2 : 0;
  }
  try {
    const State s = read_checkpoint(argv[1]);
    const int repeats = argc > 2 ? std::max(1, std::stoi(argv[2])) : 7;
    const Case c = parse_case_text(s.case_text, std::string(argv[1]) + ":/case");
    if (!c.particles.superquadric()) {
      std::fprintf(stderr, "%s: particles.shape is %s; this benchmark needs super-quadrics\n", argv[1],
                   c.particles.shape.c_str());
      return 2;
    }
    const ShapeContactOptions o = make_scene(c, s, s.clock.dt_s).sq_options;  // the engine's own

    // The pairs at the stored positions, searched once from the stored warm starts: that gives
    // this build's own warm starts (their convention is the build's). Then one drift ahead, as
    // the engine's next step sees them: x + v dt, orientation turned by omega dt.
    const ParticleArrays& P0 = s.particles;
    ParticleArrays P = P0;
    const double dt = s.clock.dt_s;
    for (std::size_t i = 0; i < P.id.size(); ++i) {
      P.x_m[i] += dt * P.v_m_s[i];
      const Quat q = (quat_exp(dt * P.omega_rad_s[i]) * particle_orientation(P, i)).normalized();
      P.orientation[i] = Vec4(q.w(), q.x(), q.y(), q.z());
    }
    std::unordered_map<std::int64_t, std::size_t> index;
    for (std::size_t i = 0; i < P.id.size(); ++i) index[P.id[i]] = i;
    std::vector<Search> searches;
    const auto& H = s.pair_history;
    for (std::size_t h = 0; h < H.id_a.size(); ++h) {
      const std::size_t a = index.at(H.id_a[h]), b = index.at(H.id_b[h]);
      const double r = P.radius_m[a] + P.radius_m[b];
      if (!((P.x_m[a] - P.x_m[b]).squaredNorm() < r * r)) continue;
      // The stored warm start is where the engine's last search ended, so it is searched from
      // there; the stored step (the engine's last change of it) carries on to the next step.
      const WarmStart stored{h < H.warm_start.size() ? H.warm_start[h] : Vec3::Zero(),
                             h < H.warm_start_frame.size() ? static_cast<WarmStartFrame>(H.warm_start_frame[h])
                                                           : WarmStartFrame::body_a};
      const Vec3 stored_step = !plain && h < H.warm_start_step.size() ? H.warm_start_step[h] : Vec3::Zero();
      const ShapeContact c0 = superquadric_pair_contact(
          particle_shape(P0, a), P0.x_m[a], particle_orientation(P0, a).normalized().toRotationMatrix(),
          particle_shape(P0, b), P0.x_m[b], particle_orientation(P0, b).normalized().toRotationMatrix(), o,
          stored.empty() ? nullptr : &stored);
      Search x{particle_shape(P, a), particle_shape(P, b), P.x_m[a], P.x_m[b], c0.warm_start, Vec3::Zero(),
               particle_orientation(P, a).normalized().toRotationMatrix(),
               particle_orientation(P, b).normalized().toRotationMatrix()};
      if (c0.touching && same_warm_start_frame(stored, c0.warm_start)) x.step = stored_step;
      searches.push_back(x);
    }
    if (searches.empty()) {
      std::fprintf(stderr, "%s: no pair of overlapping bounding spheres in the checkpoint\n", argv[1]);
      return 2;
    }

    std::vector<ShapeContact> out(searches.size());
    double best_ns = 1e300;
    for (int rep = 0; rep < repeats; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t i = 0; i < searches.size(); ++i) {
        out[i] = search(searches[i], o);
      }
      const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
      best_ns = std::min(best_ns, ns / static_cast<double>(searches.size()));
    }
    // The same, split by outcome: searches that find a contact cost more than those that prove
    // a gap (the engine skips most of the latter on a certified gap, so its mix has more of the former).
    double split_ns[2] = {1e300, 1e300};
    for (int kind = 0; kind < 2; ++kind) {
      std::vector<std::size_t> subset;
      for (std::size_t i = 0; i < searches.size(); ++i)
        if (out[i].touching == (kind == 1)) subset.push_back(i);
      if (subset.empty()) continue;
      for (int rep = 0; rep < repeats; ++rep) {
        double sink = 0.0;
        const auto t0 = std::chrono::steady_clock::now();
        for (const std::size_t i : subset) {
          sink += search(searches[i], o).overlap_m;
        }
        const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
        if (sink == 12345.678) std::printf(" ");  // keeps the loop
        split_ns[kind] = std::min(split_ns[kind], ns / static_cast<double>(subset.size()));
      }
    }
    std::int64_t touching = 0, iterations = 0, fallbacks = 0;
    for (const ShapeContact& r : out) {
      touching += r.touching ? 1 : 0;
      iterations += r.iterations;
      fallbacks += r.used_fallback ? 1 : 0;
    }
    const double n = static_cast<double>(searches.size());
    std::printf("%zu pair searches (%s warm starts, tolerance %g): %.1f ns each (best of %d), touching %.3f, "
                "%.3f Newton iterations each, fallback %.3g%%\n",
                searches.size(), plain ? "plain" : "extrapolated", o.tolerance, best_ns, repeats, touching / n,
                iterations / n, 100.0 * fallbacks / n);
    std::printf("  touching: %.1f ns each; not touching: %.1f ns each\n", split_ns[1], split_ns[0]);
    {
      // Accuracy of the touching answers: their overlap above a reference searched to 1e-15 from
      // both starts (the lower answer), in units of the pair's smallest half-extent.
      ShapeContactOptions tight = o;
      tight.tolerance = 1e-15;
      tight.max_iterations = std::max(o.max_iterations, 100);
      std::int64_t bins[5] = {0, 0, 0, 0, 0};
      double worst = 0.0;
      for (std::size_t i = 0; i < searches.size(); ++i) {
        if (!out[i].touching) continue;
        const Search& x = searches[i];
        double ref = std::min(out[i].overlap_m, search(x, tight).overlap_m);
        if (!x.warm.empty()) ref = std::min(ref, search(x, tight, &x.warm).overlap_m);
        const double e = (out[i].overlap_m - ref) / smallest_half_extent(x);
        worst = std::max(worst, e);
        ++bins[e <= 1e-12 ? 0 : e <= 1e-10 ? 1 : e <= 1e-8 ? 2 : e <= 1e-6 ? 3 : 4];
      }
      std::printf("  touching overlaps above the reference (tolerance 1e-15), of the smallest half-extent: <= 1e-12: %lld, "
                  "<= 1e-10: %lld, <= 1e-8: %lld, <= 1e-6: %lld, more: %lld; worst %.3g\n",
                  static_cast<long long>(bins[0]), static_cast<long long>(bins[1]), static_cast<long long>(bins[2]),
                  static_cast<long long>(bins[3]), static_cast<long long>(bins[4]), worst);
    }

    if (argc > 3) {
      const std::string path = argv[3];
      std::ifstream in(path, std::ios::binary);
      if (!in) {
        std::ofstream f(path, std::ios::binary);
        for (const ShapeContact& r : out) {
          const double v[4] = {r.overlap_m, r.normal.x(), r.normal.y(), r.normal.z()};
          f.write(reinterpret_cast<const char*>(v), sizeof v);
        }
        if (!f) throw Error("cannot write " + path);
        std::printf("results written to %s\n", path.c_str());
        return 0;
      }
      std::int64_t same = 0, verdicts = 0, compared = 0, lower = 0, higher = 0;
      double worst_overlap = 0.0, worst_normal = 0.0;
      for (std::size_t i = 0; i < out.size(); ++i) {
        double v[4];
        if (!in.read(reinterpret_cast<char*>(v), sizeof v)) throw Error(path + ": fewer results than pairs");
        const ShapeContact& r = out[i];
        if (v[0] == r.overlap_m && v[1] == r.normal.x() && v[2] == r.normal.y() && v[3] == r.normal.z()) ++same;
        if ((v[0] > 0.0) != r.touching) ++verdicts;
        if (v[0] > 0.0 && r.touching) {
          ++compared;
          const double L = smallest_half_extent(searches[i]);
          worst_overlap = std::max(worst_overlap, std::abs(v[0] - r.overlap_m) / L);
          // f at any normal bounds the overlap from above, so the lower one is the better answer.
          if (r.overlap_m < v[0] - 1e-9 * L) ++lower;
          if (r.overlap_m > v[0] + 1e-9 * L) ++higher;
          worst_normal = std::max(worst_normal, (Vec3(v[1], v[2], v[3]) - r.normal).norm());
        }
      }
      std::printf("against %s: %lld of %zu bit-identical, %lld verdicts differ, over %lld touching in both: "
                  "largest |overlap difference| %.3g of the smallest half-extent, largest normal difference %.3g; "
                  "overlap lower here by over 1e-9 of it: %lld, higher: %lld\n",
                  path.c_str(), static_cast<long long>(same), out.size(), static_cast<long long>(verdicts),
                  static_cast<long long>(compared), worst_overlap, worst_normal, static_cast<long long>(lower),
                  static_cast<long long>(higher));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
