// Runs the built CLI (TG_CLI_PATH) as a child process with stdin closed, and collects its exit
// status, stdout and stderr: the CLI tests judge only what a user would see.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace transgesture::test {

struct CliRun {
  int status = -1;  // exit status; -1 when killed by a signal
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `args` is appended to the program path as shell words; `cwd` (when given) is where it runs.
inline CliRun run_cli(const std::string& args, const std::filesystem::path& cwd = {}) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("tg_cli_run_" + std::to_string(::getpid()));
  fs::create_directories(d);
  std::string cmd = cwd.empty() ? "" : "cd '" + cwd.string() + "' && ";
  cmd += std::string("'") + TG_CLI_PATH + "' " + args + " </dev/null >'" + (d / "out").string() + "' 2>'" +
         (d / "err").string() + "'";
  const int rc = std::system(cmd.c_str());
  CliRun r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(d / "out"), slurp(d / "err")};
  fs::remove_all(d);
  return r;
}

}  // namespace transgesture::test
