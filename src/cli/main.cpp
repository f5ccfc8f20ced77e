// transgesture: speech audio → co-speech gestures (BVH). One binary, many subcommands.
//
// Exit status, the same for every subcommand:
//   0  success (also --help and --version)
//   1  runtime error: bad or missing input, a failed write; one line on stderr naming the
//      file, line or field at fault
//   2  usage error: unknown subcommand or option, a missing or malformed argument; one line
//      on stderr
#include <cstdio>
#include <exception>

#include "registry.hpp"
#include "transgesture/error.hpp"
#include "transgesture/version.hpp"

namespace transgesture::cli {

std::vector<Setup>& registry() {
  static std::vector<Setup> r;
  return r;
}

CLI::App* group(CLI::App& app, const std::string& name, const std::string& description) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->get_name() == name) return sub;
  CLI::App* sub = app.add_subcommand(name, description);
  sub->require_subcommand(1);
  return sub;
}

}  // namespace transgesture::cli

int main(int argc, char** argv) {
  CLI::App app{"transgesture: speech audio to co-speech gestures (TransGesture, ICMI 2022)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "transgesture " TRANSGESTURE_VERSION);
  app.footer("Exit status: 0 success, 1 runtime error (bad input, failed write), 2 usage error.");
  try {
    for (auto& setup : transgesture::cli::registry()) setup(app);
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::fprintf(stderr, "transgesture: usage error: %s (see --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "transgesture: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
