// wearstep erode MEMBER.h5 [MEMBER2.h5 ...] -o NEXT.h5: pools an ensemble's tallies and erodes.
#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "wearstep/core/error.hpp"
#include "wearstep/io/case.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/mesh_file.hpp"
#include "wearstep/run/advance.hpp"
#include "wearstep/run/pool_members.hpp"
#include "wearstep/sim/time_step.hpp"

namespace po = boost::program_options;

namespace wearstep::cli {

int cmd_erode(const std::vector<std::string>& args) {
  std::vector<std::string> inputs;
  std::string out_path;
  CommonOptions common;
  bool force = false, help = false;
  po::options_description opts(
      "wearstep erode MEMBER.h5 [MEMBER2.h5 ...] -o NEXT.h5 [options]\n\n"
      "Ends a wear window that `wearstep flow` ran, once or as an ensemble of members (forks of\n"
      "one checkpoint with different --seed, optionally a shorter time.window_revolutions, each\n"
      "flowed to the end of its window). The members' tallies are summed and their mean over the\n"
      "members' summed duration becomes wear as in `step`: W_E = alpha S_E, alpha calibrated on the\n"
      "first window unless given, the blade moved inward, checked (closed, manifold, outward, no\n"
      "self-intersection, mass balance) and NEXT.h5 written; it carries on from the first member's\n"
      "particles. With one member, flow then erode writes the same bits as step.\n\n"
      "The members must be distinct flow members of the same window, started from the same\n"
      "checkpoint, with the same case; erode refuses otherwise with one line naming the odd one.\n"
      "NEXT.h5's lineage lists every member and its fork; `wearstep inspect NEXT.h5` gives the\n"
      "standard error of each triangle's shear energy from the spread between the members beside\n"
      "the one from the blocks of the windows. The members are never modified; NEXT.h5 appears\n"
      "only when complete; the same members in the same order give the same bits for any\n"
      "--threads.\n\nOptions");
  opts.add_options()("help,h", po::bool_switch(&help), "show this help")(
      "output,o", po::value(&out_path), "checkpoint to write")(
      "force", po::bool_switch(&force), "overwrite NEXT.h5 if it exists");
  add_common_options(opts, common);
  if (const auto done = parse_subcommand("erode", args, opts, inputs)) return *done;
  if (const auto bad = apply_common_options("erode", common)) return *bad;
  if (inputs.empty() || out_path.empty()) {
    std::fprintf(stderr, "wearstep erode: need one or more member checkpoints and -o NEXT.h5 (see wearstep erode --help)\n");
    return exit_usage;
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    namespace fs = std::filesystem;
    if (!force && fs::exists(out_path)) throw Error(out_path + " exists; use --force to overwrite");
    for (const auto& in : inputs)
      if (fs::exists(out_path) && fs::exists(in) && fs::equivalent(in, out_path))
        throw Error("output " + out_path + " is the member " + in + "; write to a new file");
    const auto member = [](const std::string& path) {
      EnsembleMember m{path, "", read_checkpoint(path)};
      m.content_hash = state_content_hash(m.state);
      return m;
    };
    EnsemblePool pool(member(inputs.front()));
    for (std::size_t i = 1; i < inputs.size(); ++i) pool.add(member(inputs[i]));
    const std::string lineage = pool.lineage(), members = pool.size() >= 2 ? pool.member_list() : "",
                      parent = pool.parent_hash();
    State s = pool.finish();
    const std::string start_key = s.provenance.window_start_key;
    const Case c = parse_case_text(s.case_text, inputs.front() + " (/case)");
    const TimeStepInfo ts = derive_time_step(c);
    for (const auto& w : ts.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    ErodeResult r;
    try {
      r = erode_window(c, ts, s);
    } catch (const MeshRejected& e) {
      const std::string rejected = out_path + ".rejected.obj";
      write_obj_mm(rejected, e.V_m, e.F);
      throw Error(std::string(e.what()) + "; no checkpoint written, the rejected mesh is in " + rejected);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.provenance = make_provenance(join_command("erode", args), wall, parent);
    s.provenance.lineage = lineage;
    s.provenance.members = members;
    s.provenance.window_start_key = start_key;
    if (const auto dir = fs::path(out_path).parent_path(); !dir.empty()) fs::create_directories(dir);
    const auto w0 = std::chrono::steady_clock::now();
    write_checkpoint(out_path, s, force);
    const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    std::printf("wrote %s: step %lld, eroded from %zu member%s (%.4g s of flow in all) in %s\n", out_path.c_str(),
                static_cast<long long>(s.clock.windows_done), pool.size(), pool.size() == 1 ? "" : "s",
                r.wear.window_s, format_duration(wall).c_str());
    print_erosion(r.wear, r.crossing_next);
    print_checkpoint_size(out_path, s.particles.size(), write_s);
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wearstep erode: %s\n", e.what());
    return exit_failure;
  }
}

}  // namespace wearstep::cli
