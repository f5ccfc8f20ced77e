// The CLI's exit-status rule (src/cli/main.cpp): 0 success, 1 runtime error, 2 usage error,
// each error one line on stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_run.hpp"
#include "transgesture/version.hpp"

namespace fs = std::filesystem;
using namespace transgesture::test;

namespace {

CliRun cli(const std::string& args) { return run_cli(args); }

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(Cli, VersionComesFromTheProject) {
  const CliRun r = cli("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, std::string("transgesture ") + TRANSGESTURE_VERSION + "\n");
  const CliRun info = cli("info");
  EXPECT_EQ(info.status, 0);
  EXPECT_NE(info.out.find(std::string("transgesture ") + TRANSGESTURE_VERSION + " "), std::string::npos) << info.out;
}

TEST(Cli, HelpExitsZero) {
  const CliRun r = cli("generate --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--model"), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  for (const char* args : {"", "frobnicate", "generate --bogus-option", "generate --model",
                           "bvh", "bvh info", "train --epochs many --data x --out y",
                           "evaluate --pred x --gt y --speech /nonexistent-speech-dir"}) {
    const CliRun r = cli(args);
    EXPECT_EQ(r.status, 2) << "'" << args << "': " << r.err;
    EXPECT_EQ(lines(r.err), 1) << "'" << args << "': " << r.err;
    EXPECT_EQ(r.err.rfind("transgesture: usage error: ", 0), 0u) << r.err;
  }
}

TEST(Cli, RuntimeErrorsExitOneNamingTheFile) {
  const std::string missing = (fs::temp_directory_path() / "tg_no_such_file.bvh").string();
  const CliRun r = cli("bvh info '" + missing + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("transgesture: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
  const CliRun g = cli("generate --model '" + missing + "' --audio '" + missing + "' --out x.bvh");
  EXPECT_EQ(g.status, 1) << g.err;
  EXPECT_EQ(lines(g.err), 1) << g.err;
}
