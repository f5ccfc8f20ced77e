// `transgesture prepare`: a dataset (GENEA, BEAT, ZEGGS or flat layout) -> feature cache for training.
#include <cstdio>

#include "data/dataset.hpp"
#include "registry.hpp"

namespace {
transgesture::cli::Register reg([](CLI::App& app) {
  auto cfg = std::make_shared<transgesture::PrepareConfig>();
  auto fraction = std::make_shared<double>(0.1);
  CLI::App* cmd = app.add_subcommand("prepare", "Extract MFCCs and exponential maps of a dataset into a cache");
  cmd->add_option("--data", cfg->data, "Dataset root: GENEA (trn/ val/ tst/), BEAT, ZEGGS or a flat folder")->required();
  cmd->add_option("--out", cfg->out, "Cache folder to write")->required();
  cmd->add_option("--layout", cfg->layout, "genea | beat | zeggs | flat (default: detected)")
      ->check(CLI::IsMember({"genea", "beat", "zeggs", "flat"}));
  auto* split = cmd->add_option("--split-file", cfg->split_file, "CSV of stem,set (trn|val|tst) lines, for layouts without a split")
                    ->check(CLI::ExistingFile);
  cmd->add_option("--val-fraction", *fraction, "Share of takes drawn for validation (layouts without a split)")
      ->capture_default_str()->check(CLI::Range(0.0, 0.99))->excludes(split);
  cmd->add_option("--seed", cfg->split_seed, "Seed of the validation draw")->capture_default_str();
  cmd->add_option("--joints", cfg->joints, "Joint set (upper-body, upper-body-fingers, full-body, all) or a file of names")
      ->capture_default_str();
  cmd->add_option("--fps", cfg->fps, "Frame rate of features (motion is resampled to it)")->capture_default_str();
  cmd->add_option("--threads", cfg->threads, "Takes processed in parallel (0 = all cores)")->capture_default_str();
  cmd->callback([cfg, fraction, cmd] {
    cfg->mfcc.fps = static_cast<int>(cfg->fps);
    if (cmd->count("--val-fraction")) cfg->val_fraction = *fraction;
    const transgesture::PrepareReport r = transgesture::prepare_dataset(*cfg);
    for (const auto& p : r.problems) std::fprintf(stderr, "warning: %s\n", p.c_str());
    for (const auto& i : r.info) std::printf("%s\n", i.c_str());
    std::printf("prepared %s: %d takes computed, %d reused, %d skipped\n", cfg->out.string().c_str(), r.computed,
                r.reused, r.skipped);
  });
});
}  // namespace
