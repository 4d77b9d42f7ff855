// wearstep export DIR_OR_FILE... -o DIR [--format vtk|xdmf|all] [--frame bowl|blade] [--force]
// and wearstep export --check FILE.xdmf: checkpoints for ParaView, VTK and meshio
// (io/export.hpp, docs/export.md).
#include <boost/program_options.hpp>
#include <cstdio>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/export.hpp"

namespace po = boost::program_options;

namespace wearstep::cli {

int cmd_export(const std::vector<std::string>& args) {
  std::vector<std::string> inputs;
  std::string dir, format = "vtk", frame = "bowl", check;
  bool help = false, force = false;
  CommonOptions common;
  po::options_description opts(
      "wearstep export DIR_OR_FILE... -o DIR [--format vtk|xdmf|all] [--frame bowl|blade] [--force]\n"
      "wearstep export --check FILE.xdmf\n\n"
      "Writes checkpoints (a folder stands for its *.h5 checkpoints, e.g. a whole run) for ParaView,\n"
      "VTK and meshio, blade and particles in the same frame. vtk: per checkpoint NAME-blade.vtp and\n"
      "NAME-particles.vtp (VTK XML, binary, zlib compressed), and blade.pvd, particles.pvd over them\n"
      "in simulated time. xdmf: per checkpoint NAME-blade.xdmf and NAME-particles.xdmf (one grid each)\n"
      "with their arrays in NAME.xdmf.h5 beside them, and blade-series.xdmf, particles-series.xdmf\n"
      "(temporal collections). Fields: per triangle shear power, shear power per area, slip power,\n"
      "pressure, sliding speed (0 where untouched), touched, wear depth of the last erosion, contact\n"
      "counts; per vertex cumulative wear depth; per particle id, radius, velocity and its radial,\n"
      "tangential and vertical components, angular velocity, spin, shape and body axes\n"
      "(docs/export.md). --check reports whether an XDMF file's HDF5 references resolve.\n\nOptions");
  opts.add_options()("help,h", po::bool_switch(&help), "show this help")("output,o", po::value(&dir), "output directory")(
      "format", po::value(&format), "vtk (default), xdmf or all")(
      "frame", po::value(&frame), "bowl (default: the bowl frame at each checkpoint's blade angle) or blade")(
      "force", po::bool_switch(&force), "overwrite existing output files")(
      "check", po::value(&check), "check the HDF5 references of FILE.xdmf instead of exporting");
  add_common_options(opts, common);
  if (const auto done = parse_subcommand("export", args, opts, inputs)) return *done;
  if (const auto bad = apply_common_options("export", common)) return *bad;
  if (!check.empty()) {
    if (!inputs.empty() || !dir.empty()) {
      std::fprintf(stderr, "wearstep export: --check takes only the XDMF file (see wearstep export --help)\n");
      return exit_usage;
    }
    try {
      check_xdmf_references(check);
      std::printf("%s: every HDF5 reference resolves\n", check.c_str());
      return exit_ok;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "wearstep export: %s\n", e.what());
      return exit_failure;
    }
  }
  if (inputs.empty() || dir.empty()) {
    std::fprintf(stderr, "wearstep export: need checkpoints (files or folders) and -o DIR (see wearstep export --help)\n");
    return exit_usage;
  }
  ExportOptions options;
  options.out_dir = dir;
  options.overwrite = force;
  if (format == "vtk" || format == "xdmf" || format == "all") {
    options.vtk = format != "xdmf";
    options.xdmf = format != "vtk";
  } else {
    std::fprintf(stderr, "wearstep export: --format %s is not known (allowed: vtk, xdmf, all)\n", format.c_str());
    return exit_usage;
  }
  if (frame != "bowl" && frame != "blade") {
    std::fprintf(stderr, "wearstep export: --frame %s is not known (allowed: bowl, blade)\n", frame.c_str());
    return exit_usage;
  }
  options.frame = frame == "bowl" ? ExportFrame::bowl : ExportFrame::blade;
  try {
    const std::vector<std::string> checkpoints = expand_checkpoint_inputs(inputs);
    const std::vector<std::string> written = export_checkpoints(checkpoints, options);
    if (!common.quiet)
      std::printf("wrote %zu files for %zu checkpoints to %s (%s frame)\n", written.size(), checkpoints.size(), dir.c_str(),
                  frame.c_str());
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wearstep export: %s\n", e.what());
    return exit_failure;
  }
}

}  // namespace wearstep::cli
