// `transgesture info`: build configuration, for bug reports.
#include <cstdio>

#include <Eigen/Core>

#include "registry.hpp"

namespace {
transgesture::cli::Register reg([](CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("info", "Print the build configuration");
  cmd->callback([] {
    std::printf("transgesture 0.1.0 (C++%ld, Eigen %d.%d.%d, BLAS: OpenBLAS)\n", __cplusplus / 100 % 100,
                EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  });
});
}  // namespace
