// The pair slots: the Verlet list with the data each pair carries from step to step, kept across
// rebuilds for the pairs that stay in the list.
#include <string>
#include <tuple>
#include <utility>

#include "engine_parts.hpp"
#include "wearstep/core/error.hpp"

namespace wearstep::engine {

void PairSlots::rebuild(const std::vector<Vec3>& x_m, const std::vector<double>& radius_m, double skin_m,
                        bool half_bowl, bool shapes) {
  // Both lists are sorted by (i, j, image): walk them together. The previous list and its data
  // move to the spare buffers (no copy, no allocation once they have grown to the list's size).
  PairList& old = spare_list_;
  std::swap(old, list);
  std::swap(spare_xi_, xi_m);
  std::swap(spare_touching_, touching);
  std::swap(spare_warm_, warm_start);
  std::swap(spare_warm_step_, warm_start_step);
  std::swap(spare_gap_, gap_m);
  build_pair_list(x_m, radius_m, skin_m, list, half_bowl);
  const std::size_t m = list.size();
  xi_m.assign(m, Vec3::Zero());
  warm_start.assign(shapes ? m : 0, WarmStart{});
  warm_start_step.assign(shapes ? m : 0, Vec3::Zero());
  gap_m.assign(shapes ? m : 0, 0.0);
  touching.assign(m, 0);
  std::size_t o = 0;
  const auto check_dropped = [&](std::size_t e) {
    if (spare_touching_[e]) throw Error("a touching particle pair left the neighbour list: skin too small or time step too large");
  };
  const auto key = [](const PairList& l, std::size_t e) { return std::tuple(l.i[e], l.j[e], l.image[e]); };
  for (std::size_t k = 0; k < m && o < old.size(); ++k) {
    while (o < old.size() && key(old, o) < key(list, k)) {
      check_dropped(o);
      ++o;
    }
    if (o < old.size() && key(old, o) == key(list, k)) {
      xi_m[k] = spare_xi_[o];
      if (shapes) {
        warm_start[k] = spare_warm_[o];
        warm_start_step[k] = spare_warm_step_[o];
        gap_m[k] = spare_gap_[o];
      }
      touching[k] = spare_touching_[o];
      ++o;
    }
  }
  for (; o < old.size(); ++o) check_dropped(o);  // old pairs past the new list's last one
}

void PairSlots::set_dashpots(const std::vector<double>& mass_kg, const ContactParameters& law) {
  const std::size_t m = list.size();
  dashpots.resize(m);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < m; ++k) {
    const double ma = mass_kg[list.i[k]], mb = mass_kg[list.j[k]];
    dashpots[k] = wearstep::dashpots(law, ma * mb / (ma + mb));
  }
}

void PairSlots::load(const PairHistory& H, bool half_bowl, bool shapes) {
  std::size_t k = 0;
  for (std::size_t h = 0; h < H.size(); ++h) {
    const auto a = static_cast<std::int32_t>(H.id_a[h]), b = static_cast<std::int32_t>(H.id_b[h]);
    const int img = h < H.image.size() ? H.image[h] : 0;
    if (img != 0 && !half_bowl)
      throw Error("the checkpoint has a contact across the half bowl's seam, but bowl.symmetry is full");
    while (k < list.size() && std::tuple(list.i[k], list.j[k], int{list.image[k]}) < std::tuple(a, b, img)) ++k;
    if (k == list.size() || list.i[k] != a || list.j[k] != b || list.image[k] != img) {
      throw Error("contact history of particles " + std::to_string(a) + " and " + std::to_string(b) +
                  (img ? " (image)" : "") + " does not match particles in range: the checkpoint is inconsistent");
    }
    xi_m[k] = H.xi_m[h];
    if (shapes && h < H.warm_start.size())
      warm_start[k] = WarmStart{H.warm_start[h], h < H.warm_start_frame.size()
                                                     ? static_cast<WarmStartFrame>(H.warm_start_frame[h])
                                                     : WarmStartFrame::body_a};
    if (shapes && h < H.warm_start_step.size()) warm_start_step[k] = H.warm_start_step[h];
    if (shapes && h < H.gap_m.size()) gap_m[k] = H.gap_m[h];
    // Super-quadric rows may be near pairs kept only for their warm start (no spring).
    touching[k] = !shapes || H.xi_m[h].squaredNorm() > 0.0 ? 1 : 0;
  }
}

void PairSlots::store(PairHistory& H, bool shapes) const {
  H = PairHistory{};
  for (std::size_t k = 0; k < list.size(); ++k) {
    const WarmStart warm = shapes ? warm_start[k] : WarmStart{};
    if (!touching[k] && warm.empty()) continue;
    H.id_a.push_back(list.i[k]);
    H.id_b.push_back(list.j[k]);
    H.xi_m.push_back(xi_m[k]);
    H.warm_start.push_back(warm.normal);
    H.warm_start_frame.push_back(static_cast<std::int32_t>(warm.frame));
    H.warm_start_step.push_back(shapes ? warm_start_step[k] : Vec3::Zero());
    H.gap_m.push_back(shapes ? gap_m[k] : 0.0);
    H.image.push_back(list.image[k]);
  }
}

}  // namespace wearstep::engine
