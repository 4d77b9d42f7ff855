// XDMF exports: the mesh arrays in an HDF5 file beside the XDMF (NAME.xdmf.h5, referenced by
// its bare name, so the pair moves together), one Uniform grid per .xdmf (meshio reads one grid
// per file), and a temporal collection over checkpoints. Every field is a plain Attribute over
// a stored array (ParaView's Xdmf3 reader skips computed Function items); particles are a
// Polyvertex topology with an explicit index array (meshio needs one).
#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>

#include "export_parts.hpp"
#include "hdf5_handles.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/export.hpp"

namespace wearstep {

namespace fs = std::filesystem;
using checkpoint_io::Handle;

namespace {

struct H5Out {
  std::string path;
  Handle open(hid_t id, Handle::Closer closer, const std::string& what) const {
    if (id < 0) throw Error("cannot write " + path + ": " + what);
    return Handle(id, closer);
  }
  void check(herr_t rc, const std::string& what) const {
    if (rc < 0) throw Error("cannot write " + path + ": " + what);
  }
};

template <class T>
void write_dataset(const H5Out& out, hid_t file, const std::string& name, const std::vector<T>& v, std::size_t cols) {
  const hsize_t dims[2] = {cols > 0 ? v.size() / cols : 0, cols};
  const Handle space = out.open(H5Screate_simple(2, dims, nullptr), H5Sclose, "dataspace of " + name);
  const hid_t file_type = std::is_same_v<T, double> ? H5T_IEEE_F64LE : H5T_STD_I64LE;
  const hid_t mem_type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  const Handle lcpl = out.open(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "link properties");
  out.check(H5Pset_create_intermediate_group(lcpl.get(), 1), "link properties");
  const Handle d = out.open(H5Dcreate2(file, name.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                            H5Dclose, "cannot create dataset " + name);
  if (!v.empty())
    out.check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "cannot write dataset " + name);
}

std::string item(const std::string& h5, const std::string& dataset, std::size_t rows, std::size_t cols, bool integer) {
  return "<DataItem Dimensions=\"" + std::to_string(rows) + " " + std::to_string(cols) + "\" NumberType=\"" +
         (integer ? "Int" : "Float") + "\" Precision=\"8\" Format=\"HDF\">" + h5 + ":" + dataset + "</DataItem>";
}

}  // namespace

namespace export_parts {

void write_xdmf_arrays(const std::string& h5_path, const std::vector<const ExportMesh*>& meshes) {
  checkpoint_io::silence_hdf5_errors();
  const H5Out out{h5_path};
  Handle file = out.open(H5Fcreate(h5_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "cannot create the file");
  for (const ExportMesh* m : meshes) {
    const std::string g = "/" + m->name;
    write_dataset(out, file.get(), g + "/points_m", m->points_m, 3);
    write_dataset(out, file.get(), g + "/cells", m->cells, static_cast<std::size_t>(m->nodes_per_cell));
    for (const auto& [where, list] : {std::pair{"point_data", &m->point_data}, std::pair{"cell_data", &m->cell_data}})
      for (const ExportArray& a : *list) {
        const std::string name = g + "/" + where + "/" + a.name;
        if (a.integer)
          write_dataset(out, file.get(), name, std::vector<std::int64_t>(a.values.begin(), a.values.end()),
                        static_cast<std::size_t>(a.components));
        else
          write_dataset(out, file.get(), name, a.values, static_cast<std::size_t>(a.components));
      }
  }
  out.check(H5Fclose(file.release()), "cannot close the file");
}

std::string xdmf_grid(const ExportMesh& m, const std::string& h5_name, const std::string& grid_name, std::optional<double> time_s) {
  std::ostringstream o;
  const std::string g = "/" + m.name;
  const std::size_t npc = static_cast<std::size_t>(m.nodes_per_cell);
  o << "<Grid Name=\"" << grid_name << "\" GridType=\"Uniform\">\n";
  if (time_s) o << "  <Time Value=\"" << exact_number(*time_s) << "\"/>\n";
  o << "  <Topology TopologyType=\"" << (npc == 1 ? "Polyvertex" : "Triangle") << "\" NumberOfElements=\"" << m.cell_count()
    << "\" NodesPerElement=\"" << npc << "\">\n    " << item(h5_name, g + "/cells", m.cell_count(), npc, true)
    << "\n  </Topology>\n";
  o << "  <Geometry GeometryType=\"XYZ\">\n    " << item(h5_name, g + "/points_m", m.point_count(), 3, false)
    << "\n  </Geometry>\n";
  for (const auto& [where, center, list, rows] :
       {std::tuple{"point_data", "Node", &m.point_data, m.point_count()}, std::tuple{"cell_data", "Cell", &m.cell_data, m.cell_count()}})
    for (const ExportArray& a : *list)
      o << "  <Attribute Name=\"" << a.name << "\" AttributeType=\"" << (a.components == 3 ? "Vector" : "Scalar")
        << "\" Center=\"" << center << "\">\n    "
        << item(h5_name, g + "/" + where + "/" + a.name, rows, static_cast<std::size_t>(a.components), a.integer)
        << "\n  </Attribute>\n";
  o << "</Grid>\n";
  return o.str();
}

void write_xdmf_file(const std::string& path, const std::string& body) {
  std::ofstream o(path);
  if (!o) throw Error("cannot write " + path);
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n" << body << "</Domain>\n</Xdmf>\n";
  o.close();
  if (!o) throw Error("cannot write " + path);
}

}  // namespace export_parts

void check_xdmf_references(const std::string& xdmf_path) {
  std::ifstream in(xdmf_path);
  if (!in) throw Error("cannot read XDMF '" + xdmf_path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const fs::path folder = fs::absolute(xdmf_path).parent_path();
  const std::regex ref("Format=\"HDF\">\\s*([^<:]+):([^<\\s]+)\\s*<");
  checkpoint_io::silence_hdf5_errors();
  int refs = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), ref); it != std::sregex_iterator(); ++it, ++refs) {
    const std::string file = (*it)[1], dataset = (*it)[2];
    const fs::path where = fs::path(file).is_absolute() ? fs::path(file) : folder / file;
    if (!fs::is_regular_file(where))
      throw Error("XDMF '" + xdmf_path + "' reads '" + file + "', which is not at " + where.string() +
                  " (an XDMF finds its .h5 relative to its own folder: keep the two together)");
    const Handle f(H5Fopen(where.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (f.get() < 0) throw Error("XDMF '" + xdmf_path + "' reads '" + where.string() + "', which is not an HDF5 file");
    if (H5Oexists_by_name(f.get(), dataset.c_str(), H5P_DEFAULT) <= 0)
      throw Error("XDMF '" + xdmf_path + "' reads dataset " + dataset + " of '" + where.string() + "', which it lacks");
  }
  if (refs == 0) throw Error("XDMF '" + xdmf_path + "' references no HDF5 data");
}

}  // namespace wearstep
