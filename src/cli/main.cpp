// transgesture: speech audio → co-speech gestures (BVH). One binary, many subcommands;
// library errors become one line on stderr and exit code 1.
#include <cstdio>
#include <exception>

#include "registry.hpp"
#include "transgesture/error.hpp"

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
  app.set_version_flag("--version", "transgesture 0.1.0");
  try {
    for (auto& setup : transgesture::cli::registry()) setup(app);
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "transgesture: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
