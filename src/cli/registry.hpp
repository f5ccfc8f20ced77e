// Subcommands register themselves from their own files, so adding one touches no other file.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace transgesture::cli {

using Setup = std::function<void(CLI::App& app)>;

// Called at static-initialisation time by each subcommand file.
std::vector<Setup>& registry();

struct Register {
  explicit Register(Setup s) { registry().push_back(std::move(s)); }
};

// Finds or creates the parent group (e.g. "features", "bvh") for nested subcommands.
CLI::App* group(CLI::App& app, const std::string& name, const std::string& description);

}  // namespace transgesture::cli
