// transgesture-bench: end-to-end speed figures (one subcommand per file, e.g. train, stream).
#include <cstdio>
#include <exception>

#include "registry.hpp"

namespace transgesture::bench {
std::vector<Setup>& registry() {
  static std::vector<Setup> r;
  return r;
}
}  // namespace transgesture::bench

int main(int argc, char** argv) {
  CLI::App app{"transgesture-bench: speed of training and streaming"};
  app.require_subcommand(1);
  try {
    for (auto& setup : transgesture::bench::registry()) setup(app);
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "transgesture-bench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
