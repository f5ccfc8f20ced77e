// `transgesture synth`: writes the synthetic speech-and-gesture corpus in the GENEA 2022 layout.
#include <cstdio>
#include <memory>
#include <string>

#include "data/synth.hpp"
#include "registry.hpp"

namespace {
transgesture::cli::Register reg([](CLI::App& app) {
  auto cfg = std::make_shared<transgesture::SynthConfig>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("synth", "Write a synthetic speech-and-gesture corpus (GENEA 2022 layout)");
  c->add_option("--out", *out, "Output directory (created)")->required();
  c->add_option("--seed", cfg->seed, "Random seed; the same seed gives the same bytes")->capture_default_str();
  c->add_option("--trn", cfg->trn_takes, "Training takes")->capture_default_str();
  c->add_option("--val", cfg->val_takes, "Validation takes")->capture_default_str();
  c->add_option("--tst", cfg->tst_takes, "Test takes (audio only)")->capture_default_str();
  c->add_option("--minutes", cfg->take_minutes, "Length of each take in minutes")->capture_default_str();
  c->add_option("--speakers", cfg->num_speakers, "Number of synthetic speakers")->capture_default_str();
  c->add_option("--listening", cfg->listening,
                "Chance that a pause is a listening stretch (4-12 s, arms at rest); 0 = none")
      ->capture_default_str();
  c->add_option("--threads", cfg->threads, "Takes rendered in parallel (0 = all cores)")->capture_default_str();
  c->add_flag("--quiet", *quiet, "No progress output");
  c->callback([cfg, out, quiet] {
    transgesture::write_synth_corpus(*out, *cfg, !*quiet);
    if (!*quiet)
      std::fprintf(stderr, "synth: wrote %d trn, %d val, %d tst takes to %s\n", cfg->trn_takes, cfg->val_takes,
                   cfg->tst_takes, out->c_str());
  });
});
}  // namespace
