#pragma once
// Plain mesh files for looking at a blade in another program (ParaView, MeshLab, Blender).
#include <string>

#include "wearstep/core/types.hpp"

namespace wearstep {

// Wavefront OBJ, vertices in mm (a blade is a few mm: metres make viewers' grids useless).
// Written atomically like a checkpoint. Throws Error when the file cannot be written.
void write_obj_mm(const std::string& path, const MatrixX3d& V_m, const MatrixX3i& F);

}  // namespace wearstep
