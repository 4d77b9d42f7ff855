#pragma once
// An ensemble of one wear window: members are forks (fork --seed k, optionally with a shorter
// time.window_revolutions) of one checkpoint, each run to the end of its window without erosion
// (wearstep flow). Pooling checks that they are distinct samples of the same window and sums
// their tallies into the first member, whose particles carry on; the erosion then uses the
// pooled tally's mean over the members' summed duration (wear/blade_wear.hpp).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "wearstep/core/error.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep {

struct EnsembleMember {
  std::string name;          // how the user named it (a path), for messages
  std::string content_hash;  // state_content_hash(state), computed by the caller (io)
  State state;
};

// A member that cannot be pooled with the first: the message names it and the reason.
class PoolRefused : public Error {
 public:
  PoolRefused(const std::string& message, std::size_t member) : Error(message), member(member) {}
  std::size_t member;  // index of the odd member
};

// Pools members one at a time, so only two states are in memory at once. Each member is checked,
// in this order, and PoolRefused thrown at the first check it fails: its window complete and not
// eroded (run/advance.hpp erosion_pending); a state not given before (content hash); a tally
// not given before (a fork of a member copies its tally); then against the first member: the same case text; the same window (index, start time and angle,
// time step, step count); the same window-start key (Provenance::window_start_key: the
// checkpoint the window started from, up to velocities and window length).
//
// The pooled state is the first member's with the tallies of all summed in member order (so the
// same members in the same order give the same bits for any thread count): every per-triangle
// tally, the blocks, the blade energy and torque impulse of the window, and the super-quadric
// contact statistics; with two or more members, Tally::members and the per-member squared shear
// energies. One member comes back unchanged.
class EnsemblePool {
 public:
  explicit EnsemblePool(EnsembleMember first);
  void add(EnsembleMember member);
  std::size_t size() const { return hashes_.size(); }
  // The lineage of the eroded state (Provenance::lineage): the first member's ancestors, then
  // the ancestors of each other member not listed yet and that member, then the first member
  // (the parent) last; every ancestor once, each after its own ancestors.
  std::string lineage() const;
  // Provenance::members: "<content hash> <command>" per member, in order.
  const std::string& member_list() const { return member_list_; }
  const std::string& parent_hash() const { return hashes_.front(); }
  // The pooled state; the pool is empty afterwards.
  State finish();

 private:
  [[noreturn]] void refuse(const EnsembleMember& m, const std::string& why) const;
  void check_pending(const EnsembleMember& m) const;
  State state_;
  std::string first_name_, first_command_, lineage_, member_list_;
  std::vector<std::string> hashes_;
  std::vector<std::uint64_t> tallies_;  // fingerprints of the members' shear energies
  std::vector<std::string> listed_;  // content hashes in lineage_, sorted
};

// Relative standard error of one triangle's pooled shear energy from the spread between the
// members (independent samples): sqrt(var / N) / mean over the N member energies; NaN unless the
// tally is pooled (Tally::members >= 2) and the triangle has energy.
double shear_power_relative_error_between_members(const Tally& t, std::size_t triangle);

}  // namespace wearstep
