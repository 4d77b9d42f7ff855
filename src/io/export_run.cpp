// Exporting a set of checkpoints (a lifespan, a folder): per checkpoint the meshes in each
// format, then the collections over simulated time (include/wearstep/io/export.hpp).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "export_parts.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/export.hpp"

namespace wearstep {

namespace fs = std::filesystem;
using namespace export_parts;

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

struct Exported {
  std::string stem, source;
  ExportStamp stamp;
  std::size_t blade_cells = 0, particles = 0;
};

void write_pvd(const std::string& path, const std::vector<Exported>& list, const std::string& part) {
  std::ofstream o(path);
  if (!o) throw Error("cannot write " + path);
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n";
  for (const Exported& e : list)
    o << "<DataSet timestep=\"" << exact_number(e.stamp.time_s) << "\" part=\"0\" step_index=\"" << e.stamp.step_index
      << "\" window_fraction=\"" << exact_number(e.stamp.window_fraction) << "\" file=\"" << e.stem << "-" << part << ".vtp\"/>\n";
  o << "</Collection>\n</VTKFile>\n";
  o.close();
  if (!o) throw Error("cannot write " + path);
}

}  // namespace

std::vector<std::string> expand_checkpoint_inputs(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const std::string& item : items) {
    std::error_code ec;
    if (fs::is_directory(item, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(item)) {
        const std::string name = e.path().filename().string();
        if (e.is_regular_file() && ends_with(name, ".h5") && !ends_with(name, ".xdmf.h5")) found.push_back(e.path().string());
      }
      if (found.empty()) throw Error("folder '" + item + "' holds no checkpoints (*.h5)");
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else if (fs::exists(item, ec)) {
      out.push_back(item);
    } else {
      throw Error("'" + item + "': no such file or folder");
    }
  }
  return out;
}

std::vector<std::string> export_checkpoints(const std::vector<std::string>& checkpoints, const ExportOptions& opt) {
  if (checkpoints.empty()) throw Error("no checkpoints to export");
  if (!opt.vtk && !opt.xdmf) throw Error("no export format chosen");
  const fs::path dir(opt.out_dir);
  // Output names come from the checkpoints' file names, so two with one name would collide.
  std::map<std::string, std::string> stems;
  std::vector<std::string> planned;
  for (const std::string& c : checkpoints) {
    const std::string stem = fs::path(c).stem().string();
    if (const auto [it, fresh] = stems.emplace(stem, c); !fresh)
      throw Error("checkpoints '" + it->second + "' and '" + c + "' have the same name; export them to separate folders");
    if (opt.vtk)
      for (const char* part : {"-blade.vtp", "-particles.vtp"}) planned.push_back((dir / (stem + part)).string());
    if (opt.xdmf)
      for (const char* part : {"-blade.xdmf", "-particles.xdmf", ".xdmf.h5"}) planned.push_back((dir / (stem + part)).string());
  }
  if (opt.vtk)
    for (const char* name : {"blade.pvd", "particles.pvd"}) planned.push_back((dir / name).string());
  if (opt.xdmf)
    for (const char* name : {"blade-series.xdmf", "particles-series.xdmf"}) planned.push_back((dir / name).string());
  if (!opt.overwrite)
    for (const std::string& p : planned)
      if (fs::exists(p)) throw Error("'" + p + "' exists; use --force to overwrite");
  fs::create_directories(dir);

  std::vector<Exported> done;
  std::map<std::string, std::pair<std::string, std::string>> grids;  // stem -> blade, particle grid XML
  for (const std::string& c : checkpoints) {
    const State s = read_checkpoint(c);
    const std::string stem = fs::path(c).stem().string();
    const ExportMesh blade = blade_export_mesh(s, opt.frame);
    const ExportMesh particles = particle_export_mesh(s, opt.frame);
    const ExportStamp stamp = export_stamp(s);
    if (opt.vtk) {
      write_vtp((dir / (stem + "-blade.vtp")).string(), blade, stamp);
      write_vtp((dir / (stem + "-particles.vtp")).string(), particles, stamp);
    }
    if (opt.xdmf) {
      const std::string h5 = stem + ".xdmf.h5";
      write_xdmf_arrays((dir / h5).string(), {&blade, &particles});
      auto& [g_blade, g_particles] = grids[stem];
      g_blade = xdmf_grid(blade, h5, stem, stamp.time_s);
      g_particles = xdmf_grid(particles, h5, stem, stamp.time_s);
      write_xdmf_file((dir / (stem + "-blade.xdmf")).string(), xdmf_grid(blade, h5, stem, std::nullopt));
      write_xdmf_file((dir / (stem + "-particles.xdmf")).string(), xdmf_grid(particles, h5, stem, std::nullopt));
    }
    done.push_back({stem, c, stamp, blade.cell_count(), particles.point_count()});
  }
  std::stable_sort(done.begin(), done.end(), [](const Exported& a, const Exported& b) { return a.stamp.time_s < b.stamp.time_s; });
  for (std::size_t i = 1; i < done.size(); ++i)
    if (done[i].stamp.time_s == done[i - 1].stamp.time_s)
      throw Error("checkpoints '" + done[i - 1].source + "' and '" + done[i].source + "' have the same simulated time " +
                  exact_number(done[i].stamp.time_s) + " s; a time series needs distinct times (export them to separate folders)");
  if (opt.vtk) {
    write_pvd((dir / "blade.pvd").string(), done, "blade");
    write_pvd((dir / "particles.pvd").string(), done, "particles");
  }
  if (opt.xdmf)
    for (const bool is_blade : {true, false}) {
      const std::string name = is_blade ? "blade" : "particles";
      std::string body = "<Grid Name=\"" + name + "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
      for (const Exported& e : done) body += is_blade ? grids[e.stem].first : grids[e.stem].second;
      body += "</Grid>\n";
      write_xdmf_file((dir / (name + "-series.xdmf")).string(), body);
    }
  for (const std::string& p : planned)
    if (ends_with(p, ".xdmf")) check_xdmf_references(p);
  return planned;
}

}  // namespace wearstep
