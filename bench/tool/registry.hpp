// transgesture-bench subcommands register themselves from their own files (bench_<name>.cpp),
// the same pattern as src/cli/registry.hpp.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace transgesture::bench {

using Setup = std::function<void(CLI::App& app)>;

std::vector<Setup>& registry();

struct Register {
  explicit Register(Setup s) { registry().push_back(std::move(s)); }
};

}  // namespace transgesture::bench
