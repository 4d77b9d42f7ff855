#pragma once
// Statistics of super-quadric contact detection. Integer sums and a max: merging in any order
// gives the same result, so per-thread counters reduce deterministically. The state keeps one
// per window (State::contact_stats); the engine one per thread and one per run.
#include <algorithm>
#include <cstdint>

namespace wearstep {

struct ContactCounters {
  std::int64_t evaluated = 0;        // narrow-phase calls that got past the cheap rejection
  std::int64_t touching = 0;
  std::int64_t fast_iterations = 0;  // Newton iterations, summed
  std::int64_t fallbacks = 0;        // calls where the fallback (EPA) ran
  std::int64_t failures = 0;         // calls where the fallback too missed its tolerance
  double worst_residual = 0.0;       // largest residual (overlap error / smallest half-extent)

  void merge(const ContactCounters& o) {
    evaluated += o.evaluated;
    touching += o.touching;
    fast_iterations += o.fast_iterations;
    fallbacks += o.fallbacks;
    failures += o.failures;
    worst_residual = std::max(worst_residual, o.worst_residual);
  }
  double mean_iterations() const { return evaluated > 0 ? double(fast_iterations) / double(evaluated) : 0.0; }
  double fallback_rate() const { return evaluated > 0 ? double(fallbacks) / double(evaluated) : 0.0; }
  double failure_rate() const { return evaluated > 0 ? double(failures) / double(evaluated) : 0.0; }
};

}  // namespace wearstep
