#pragma once
// Exports of checkpoints for ParaView, VTK and meshio: VTK XML PolyData (.vtp, binary, zlib
// compressed) with a .pvd collection over the checkpoints, and XDMF (one grid per file, its
// arrays in an HDF5 file beside it) with a temporal collection. docs/export.md describes the
// files and every field. Writers throw Error naming the file when they cannot write.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "wearstep/state/state.hpp"

namespace wearstep {

// Frame of the exported coordinates: the bowl frame at the checkpoint's blade angle (blade and
// particles together, as the simulation sees them), or the blade frame (both turned by -angle,
// so the blade stands still across a lifespan; vectors are turned, not made relative).
enum class ExportFrame { bowl, blade };

// One named array of an export mesh: `components` values per point or cell, row by row.
// `integer` arrays hold whole numbers and are written as Int64.
struct ExportArray {
  std::string name;
  int components = 1;
  bool integer = false;
  std::vector<double> values;
};

// A point set with cells of one kind: triangles (nodes_per_cell 3) or single vertices (1).
struct ExportMesh {
  std::string name;                  // "blade" or "particles"
  std::vector<double> points_m;      // 3 per point
  int nodes_per_cell = 3;
  std::vector<std::int64_t> cells;   // nodes_per_cell indices per cell
  std::vector<ExportArray> point_data, cell_data;
  std::size_t point_count() const { return points_m.size() / 3; }
  std::size_t cell_count() const { return cells.size() / static_cast<std::size_t>(nodes_per_cell); }
};

// Scalars that say which checkpoint a mesh comes from (VTK field data).
struct ExportStamp {
  double time_s = 0;           // /run/time_s
  std::int64_t step_index = 0; // completed wear windows (/run/step_index)
  double window_fraction = 0;  // window_steps_done / window_steps_total of the window in progress
  double blade_angle_rad = 0;
};

// The blade: worn vertices, triangles, per triangle shear power, shear power per area, slip
// power, pressure, sliding speed (0 where untouched), touched (1 when the triangle had contact
// time in the window), wear depth W_E of the last erosion, contact counts; per vertex the
// cumulative wear depth.
ExportMesh blade_export_mesh(const State& s, ExportFrame frame);
// The particles as vertices: id, radius, velocity and its radial, tangential and vertical
// components, angular velocity and spin, half-extents, blockiness, body axes scaled by the
// half-extents.
ExportMesh particle_export_mesh(const State& s, ExportFrame frame);
ExportStamp export_stamp(const State& s);

void write_vtp(const std::string& path, const ExportMesh& mesh, const ExportStamp& stamp);

struct ExportOptions {
  std::string out_dir;
  ExportFrame frame = ExportFrame::bowl;
  bool vtk = true;    // NAME-blade.vtp, NAME-particles.vtp, blade.pvd, particles.pvd
  bool xdmf = false;  // NAME-blade.xdmf, NAME-particles.xdmf, NAME.xdmf.h5, blade-series.xdmf, particles-series.xdmf
  bool overwrite = false;
};

// Checkpoint files named by `items`: a file stands for itself, a directory for its *.h5 files
// except exported *.xdmf.h5 ones. Throws Error for a missing path or an empty directory.
std::vector<std::string> expand_checkpoint_inputs(const std::vector<std::string>& items);

// Exports every checkpoint (in order of simulated time) and the collections over them; returns
// the files written. Refuses, before writing anything, outputs that exist unless overwrite, and
// two checkpoints with the same file name. Reads one checkpoint at a time.
std::vector<std::string> export_checkpoints(const std::vector<std::string>& checkpoints, const ExportOptions& options);

// Checks that every HDF5 reference of an XDMF file resolves from the XDMF's folder to an
// existing file and dataset; throws Error naming the XDMF, the reference and where it looked.
void check_xdmf_references(const std::string& xdmf_path);

}  // namespace wearstep
