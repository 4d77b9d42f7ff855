#pragma once
// Shared pieces of the command line: subcommand entry points, progress display, provenance.
#include <boost/program_options/options_description.hpp>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "wearstep/io/case.hpp"
#include "wearstep/run/advance.hpp"
#include "wearstep/sim/window.hpp"
#include "wearstep/state/state.hpp"

namespace wearstep::cli {

// Exit codes: 0 success, 1 failure while working (bad file, refused case, failed check),
// 2 bad usage (unknown option, missing argument).
inline constexpr int exit_ok = 0, exit_failure = 1, exit_usage = 2;

int cmd_init(const std::vector<std::string>& args);
int cmd_step(const std::vector<std::string>& args);
int cmd_inspect(const std::vector<std::string>& args);
int cmd_run(const std::vector<std::string>& args);
int cmd_fork(const std::vector<std::string>& args);
int cmd_diff(const std::vector<std::string>& args);
int cmd_export(const std::vector<std::string>& args);
int cmd_flow(const std::vector<std::string>& args);
int cmd_erode(const std::vector<std::string>& args);

// What `step`, `run` and `flow` ask of one advance.
struct StepRequest {
  std::string out_path;
  double until = 1.0;
  long long max_steps = 0;
  bool force = false, quiet = false;
  bool brief = false;  // one summary line (run prints one per step)
  bool erode = true;   // false: flow, the window alone (its erosion is left to `erode`)
  std::string command;
};
// Advances `s` (window, then erosion when the window completes, unless !req.erode) and writes
// req.out_path. A rejected mesh is written beside the output as OUT.rejected.obj and reported by
// throwing.
void advance_and_write(const Case& c, const TimeStepInfo& ts, State& s, const StepRequest& req);
// The lines `step` prints about an erosion: wear, mass balance, deepest wear, blade crossing.
void print_erosion(const WearReport& wear, const BladeCrossing& crossing_next);

// Prints progress to stderr: a rewritten line on a terminal, one line every few seconds
// otherwise; nothing when quiet.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet);
  void operator()(const Progress& p);
  void finish();

 private:
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
  std::string phase_;
  bool open_line_ = false;
};

// Parses a subcommand's arguments: `opts` plus one positional argument stored in `positional`.
// Returns an exit code when the command is done (--help printed, or a usage error reported),
// nothing when it should go on.
std::optional<int> parse_subcommand(const char* name, const std::vector<std::string>& args,
                                    const boost::program_options::options_description& opts, std::string& positional);
// The same with any number of positional arguments.
std::optional<int> parse_subcommand(const char* name, const std::vector<std::string>& args,
                                    const boost::program_options::options_description& opts,
                                    std::vector<std::string>& positionals);

// The options every subcommand takes: --threads N (0 or absent: all cores) and --quiet (no
// progress output). add_common_options adds them to a subcommand's options; after parsing,
// apply_common_options checks them and sets the thread count, or returns the exit code of a
// usage error it has reported.
struct CommonOptions {
  int threads = 0;
  bool quiet = false;
};
void add_common_options(boost::program_options::options_description& opts, CommonOptions& common);
std::optional<int> apply_common_options(const char* name, const CommonOptions& common);

void set_threads(int threads);       // 0: OpenMP default
int current_threads();
Provenance make_provenance(const std::string& command, double wall_time_s, const std::string& parent_hash);
std::string join_command(const std::string& sub, const std::vector<std::string>& args);
std::string format_duration(double seconds);
double peak_memory_mib();

// The body of `step` (erode = true) and `flow` (false): options --until, --max-steps, --force,
// -o, the input checkpoint; `help_text` heads the --help.
int window_subcommand(const char* name, const std::vector<std::string>& args, bool erode, const char* help_text);

// Prints "  checkpoint: X MiB, Y bytes per particle, written in Z s" for a file just written.
void print_checkpoint_size(const std::string& path, std::size_t particles, double write_s);

// JSON pieces for --json output: a number with 9 significant digits (null when not finite), a
// string's escaped body, and a quoted string.
std::string num(double v);
std::string json_escape(const std::string& s);
inline std::string json_string(const std::string& s) { return "\"" + json_escape(s) + "\""; }  // peak resident set size of this process

}  // namespace wearstep::cli
