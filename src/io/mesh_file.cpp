#include "wearstep/io/mesh_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "wearstep/core/error.hpp"

namespace wearstep {

void write_obj_mm(const std::string& path, const MatrixX3d& V_m, const MatrixX3i& F) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) throw Error("cannot write " + tmp);
    out.precision(9);
    out << "# wearstep blade mesh, vertices in mm\n";
    for (Eigen::Index v = 0; v < V_m.rows(); ++v)
      out << "v " << V_m(v, 0) * 1e3 << " " << V_m(v, 1) * 1e3 << " " << V_m(v, 2) * 1e3 << "\n";
    for (Eigen::Index f = 0; f < F.rows(); ++f) out << "f " << F(f, 0) + 1 << " " << F(f, 1) + 1 << " " << F(f, 2) + 1 << "\n";
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw Error("cannot write " + tmp);
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

}  // namespace wearstep
