// `transgesture prepare`: a GENEA-layout dataset -> feature cache for training.
#include <cstdio>

#include "data/dataset.hpp"
#include "registry.hpp"

namespace {
transgesture::cli::Register reg([](CLI::App& app) {
  auto cfg = std::make_shared<transgesture::PrepareConfig>();
  CLI::App* cmd = app.add_subcommand("prepare", "Extract MFCCs and exponential maps of a GENEA-layout dataset into a cache");
  cmd->add_option("--data", cfg->data, "Dataset root with trn/ val/ tst/ (GENEA 2022 layout)")->required();
  cmd->add_option("--out", cfg->out, "Cache folder to write")->required();
  cmd->add_option("--joints", cfg->joints, "Joint set (upper-body, upper-body-fingers, full-body, all) or a file of names")
      ->capture_default_str();
  cmd->add_option("--fps", cfg->fps, "Frame rate of features")->capture_default_str();
  cmd->add_option("--threads", cfg->threads, "Takes processed in parallel (0 = all cores)")->capture_default_str();
  cmd->callback([cfg] {
    cfg->mfcc.fps = static_cast<int>(cfg->fps);
    const transgesture::PrepareReport r = transgesture::prepare_dataset(*cfg);
    for (const auto& p : r.problems) std::fprintf(stderr, "warning: %s\n", p.c_str());
    std::printf("prepared %s: %d takes computed, %d reused, %d skipped\n", cfg->out.string().c_str(), r.computed,
                r.reused, r.skipped);
  });
});
}  // namespace
