#pragma once
// Running the wearstep command line from tests: exit code and output, and a scratch folder per
// test process that is removed at exit.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

namespace wearstep::test {

struct Run {
  int exit_code;
  std::string output;  // stdout and stderr together
};

// Whether the command line would run on more than one thread: the subcommands that simulate or
// write a checkpoint (the writer compresses in parallel), unless given --threads 1.
inline bool uses_several_threads(const std::string& args) {
  std::istringstream in(args);
  std::string sub, word, previous;
  in >> sub;
  if (sub != "init" && sub != "step" && sub != "run" && sub != "fork" && sub != "flow" && sub != "erode") return false;
  while (in >> word) {
    if (previous == "--threads") return word != "1";
    previous = word;
  }
  return true;  // the default: all cores
}

// Whether the running test case is tagged [run] (CTest runs those RUN_SERIAL).
inline bool current_test_runs_serial() {
  const std::string name = Catch::getResultCapture().getCurrentTestName();
  for (const Catch::TestCase& tc : Catch::getRegistryHub().getTestCaseRegistry().getAllTests())
    if (tc.name == name)
      return std::find(tc.lcaseTags.begin(), tc.lcaseTags.end(), "run") != tc.lcaseTags.end();
  return false;
}

inline Run run_cli(const std::string& args) {
  // Two threads beside other tests would share the 2 cores of the machines the tests run on.
  if (uses_several_threads(args) && !current_test_runs_serial())
    FAIL("this test runs `wearstep " << args << "` on more than one thread: tag it [run] (RUN_SERIAL) or pass --threads 1");
  const std::string cmd = std::string(WEARSTEP_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, out};
}

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    fs::path d = fs::temp_directory_path() / ("wearstep-test-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

inline std::string scratch(const std::string& name) { return (scratch_dir() / name).string(); }

inline std::string source_path(const std::string& relative) { return std::string(WEARSTEP_SOURCE_DIR) + "/" + relative; }

}  // namespace wearstep::test
