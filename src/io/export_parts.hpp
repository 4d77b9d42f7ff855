#pragma once
// What the export writers share (private to src/io).
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "wearstep/io/export.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep::export_parts {

// Time run so far in the current wear window: the tallies are sums over it, so the powers are
// the tallied energies divided by it.
inline double window_time_s(const State& s) {
  return s.clock.dt_s * static_cast<double>(s.clock.window_steps_done);
}

// A double in 17 significant digits: read back exactly (times in the collections).
inline std::string exact_number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// The meshes' points, cells and fields in one HDF5 file, /NAME/points_m, /NAME/cells,
// /NAME/point_data/FIELD, /NAME/cell_data/FIELD (export_xdmf.cpp).
void write_xdmf_arrays(const std::string& h5_path, const std::vector<const ExportMesh*>& meshes);
// One Uniform grid of `m`, its arrays in `h5_name` (relative to the XDMF's folder), with a Time
// element when it is part of a temporal collection (meshio refuses Time in a lone grid).
std::string xdmf_grid(const ExportMesh& m, const std::string& h5_name, const std::string& grid_name,
                      std::optional<double> time_s);
// An XDMF file holding `body` (grids) in its Domain.
void write_xdmf_file(const std::string& path, const std::string& body);

}  // namespace wearstep::export_parts
