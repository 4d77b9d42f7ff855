#include "wearstep/run/pool_members.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <sstream>

#include "wearstep/run/advance.hpp"

namespace wearstep {

namespace {

std::string percent(std::int64_t done, std::int64_t total) {
  std::ostringstream o;
  o.precision(3);
  o << (total > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 0.0) << "%";
  return o.str();
}

// The first "section.key = value" that differs between the first member's case text `a` and
// another's `b` (case_to_ini writes one per line, under "[section]" headers), as
// "section.key = (b's value) against (a's value)".
std::string first_case_difference(const std::string& a, const std::string& b) {
  const auto entries = [](const std::string& text) {
    std::vector<std::pair<std::string, std::string>> out;
    std::istringstream in(text);
    std::string line, section;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (line[0] == '[') {
        section = line.substr(1, line.find(']') - 1);
        continue;
      }
      const auto eq = line.find(" = ");
      if (eq == std::string::npos) continue;
      out.emplace_back(section + "." + line.substr(0, eq), line.substr(eq + 3));
    }
    return out;
  };
  const auto ea = entries(a), eb = entries(b);
  for (std::size_t i = 0; i < std::max(ea.size(), eb.size()); ++i) {
    if (i >= ea.size()) return eb[i].first + " (only in the second)";
    if (i >= eb.size()) return ea[i].first + " (only in the first)";
    if (ea[i] != eb[i]) return ea[i].first + " = " + eb[i].second + " against " + ea[i].second;
  }
  return "the comments";
}

// FNV-1a over the bits of a tally's shear energies: tells a copied tally (a fork of a member).
std::uint64_t tally_fingerprint(const Tally& t) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const double e : t.shear_energy_J) {
    const auto w = std::bit_cast<std::uint64_t>(e);
    for (int i = 0; i < 8; ++i) {
      h ^= (w >> (8 * i)) & 0xffu;
      h *= 0x100000001b3ULL;
    }
  }
  return h;
}

void add_into(std::vector<double>& to, const std::vector<double>& from) {
  for (std::size_t f = 0; f < to.size(); ++f) to[f] += from[f];
}
void add_into(std::vector<std::int64_t>& to, const std::vector<std::int64_t>& from) {
  for (std::size_t f = 0; f < to.size(); ++f) to[f] += from[f];
}

}  // namespace

void EnsemblePool::refuse(const EnsembleMember& m, const std::string& why) const {
  throw PoolRefused(m.name + ": " + why, hashes_.size());
}

void EnsemblePool::check_pending(const EnsembleMember& m) const {
  if (erosion_pending(m.state)) return;
  const RunClock& k = m.state.clock;
  if (k.window_steps_done < k.window_steps_total)
    refuse(m, "its window is " + percent(k.window_steps_done, k.window_steps_total) +
                  " done: run wearstep flow on it to the end of the window first");
  if (k.windows_done == 0) refuse(m, "not a flow member: step 0 (made by init) has no window to erode; flow it first");
  refuse(m, "not a flow member: its window " + std::to_string(k.windows_done) +
                " was eroded already (a step, run or erode output); members come from wearstep flow");
}

EnsemblePool::EnsemblePool(EnsembleMember first) {
  check_pending(first);
  first_name_ = first.name;
  first_command_ = first.state.provenance.command;
  lineage_ = first.state.provenance.lineage;
  {
    std::istringstream in(lineage_);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) listed_.push_back(line.substr(0, line.find(' ')));
    std::sort(listed_.begin(), listed_.end());
  }
  member_list_ = first.content_hash + " " + first_command_ + "\n";
  hashes_.push_back(first.content_hash);
  tallies_.push_back(tally_fingerprint(first.state.tally));
  state_ = std::move(first.state);
}

void EnsemblePool::add(EnsembleMember m) {
  const RunClock& k = m.state.clock;
  const RunClock& k0 = state_.clock;
  check_pending(m);
  if (std::find(hashes_.begin(), hashes_.end(), m.content_hash) != hashes_.end())
    refuse(m, "the same state as another member (content hash " + m.content_hash +
                  "): members must be distinct samples, forks with different --seed");
  if (std::find(tallies_.begin(), tallies_.end(), tally_fingerprint(m.state.tally)) != tallies_.end())
    refuse(m, "its tally is another member's (a fork of a member?): members must be independent samples, each "
              "flowed from its own fork of the window's start");
  if (m.state.case_text != state_.case_text)
    refuse(m, "its case differs from " + first_name_ + "'s: " + first_case_difference(state_.case_text, m.state.case_text) +
                  "; the members of a window differ only in their seed");
  if (k.windows_done != k0.windows_done || k.window_start_time_s != k0.window_start_time_s ||
      k.window_start_angle_rad != k0.window_start_angle_rad || k.dt_s != k0.dt_s ||
      k.window_steps_total != k0.window_steps_total) {
    std::ostringstream o;
    o.precision(9);
    o << "a different window from " << first_name_ << "'s: window " << k.windows_done << " started at t = "
      << k.window_start_time_s << " s, " << k.window_steps_total << " steps of " << k.dt_s << " s, against window "
      << k0.windows_done << " at t = " << k0.window_start_time_s << " s, " << k0.window_steps_total << " steps of "
      << k0.dt_s << " s; the members of a window start together";
    refuse(m, o.str());
  }
  const std::string& key = m.state.provenance.window_start_key;
  const std::string& key0 = state_.provenance.window_start_key;
  if (key.empty() || key0.empty())
    refuse(m, "cannot tell which checkpoint its window started from (" + (key.empty() ? m.name : first_name_) +
                  " was written before format 6): flow the members again");
  if (key != key0)
    refuse(m, "its window started from another checkpoint than " + first_name_ + "'s (window-start key " + key +
                  " against " + key0 + "): the members of a window are forks (fork --seed) of one parent");
  const std::size_t n = state_.tally.shear_energy_J.size();
  if (m.state.tally.shear_energy_J.size() != n) refuse(m, "its blade has another number of triangles");

  // The sums, in member order.
  Tally& t = state_.tally;
  const Tally& u = m.state.tally;
  // Welford: with k members pooled so far, M2 += (x - mean_k) (x - mean_k+1).
  if (hashes_.size() == 1) t.member_shear_m2_J2.assign(n, 0.0);
  const double pooled = static_cast<double>(hashes_.size());
  for (std::size_t f = 0; f < n; ++f) {
    const double x = u.shear_energy_J[f], before = t.shear_energy_J[f] / pooled;
    const double after = (t.shear_energy_J[f] + x) / (pooled + 1.0);
    t.member_shear_m2_J2[f] += (x - before) * (x - after);
  }
  add_into(t.shear_energy_J, u.shear_energy_J);
  add_into(t.slip_energy_J, u.slip_energy_J);
  add_into(t.normal_impulse_N_s, u.normal_impulse_N_s);
  add_into(t.sliding_distance_m, u.sliding_distance_m);
  add_into(t.contact_time_s, u.contact_time_s);
  add_into(t.contact_steps, u.contact_steps);
  add_into(t.contacts_started, u.contacts_started);
  add_into(t.shear_block_J, u.shear_block_J);
  add_into(t.shear_block_sq_J2, u.shear_block_sq_J2);
  t.blocks_done += u.blocks_done;
  t.members = static_cast<std::int64_t>(hashes_.size() + 1);
  state_.clock.blade_energy_J += m.state.clock.blade_energy_J;
  state_.clock.torque_impulse_N_m_s += m.state.clock.torque_impulse_N_m_s;
  state_.contact_stats.merge(m.state.contact_stats);

  // Its ancestors not listed yet, then itself.
  std::istringstream in(m.state.provenance.lineage);
  std::string line;
  const auto list = [&](const std::string& hash, const std::string& text) {
    const auto at = std::lower_bound(listed_.begin(), listed_.end(), hash);
    if (at != listed_.end() && *at == hash) return;
    listed_.insert(at, hash);
    lineage_ += text + "\n";
  };
  while (std::getline(in, line))
    if (!line.empty()) list(line.substr(0, line.find(' ')), line);
  list(m.content_hash, m.content_hash + " " + m.state.provenance.command);
  member_list_ += m.content_hash + " " + m.state.provenance.command + "\n";
  hashes_.push_back(m.content_hash);
  tallies_.push_back(tally_fingerprint(m.state.tally));
}

std::string EnsemblePool::lineage() const { return lineage_ + hashes_.front() + " " + first_command_ + "\n"; }

State EnsemblePool::finish() { return std::move(state_); }

double shear_power_relative_error_between_members(const Tally& t, std::size_t f) {
  const double n = static_cast<double>(t.members);
  if (t.members < 2 || f >= t.member_shear_m2_J2.size() || !(t.shear_energy_J[f] > 0.0)) return std::nan("");
  const double mean = t.shear_energy_J[f] / n;
  const double var = std::max(0.0, t.member_shear_m2_J2[f] / (n - 1.0));
  return std::sqrt(var / n) / mean;
}

}  // namespace wearstep
