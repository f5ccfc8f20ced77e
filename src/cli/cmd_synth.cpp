// `transgesture synth`: writes the synthetic speech-and-gesture corpus in the GENEA 2022 layout.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "data/synth.hpp"
#include "data/synth_skeleton.hpp"
#include "data/synth_tts.hpp"
#include "motion/genea.hpp"
#include "transgesture/error.hpp"
#include "registry.hpp"

namespace {
// flite when this build has it (byte-reproducible), else pulse. espeak-ng is opt-in: its
// samples vary slightly from call to call (state it keeps between texts), docs/synth.md.
std::string default_voices() {
  return transgesture::tts_available(transgesture::TtsEngine::flite) ? "flite" : "pulse";
}

// "pulse" or a comma-separated list of TTS engines.
std::vector<std::string> parse_voices(const std::string& s) {
  std::vector<std::string> out;
  if (s == "pulse") return out;
  size_t start = 0;
  for (;;) {
    const size_t comma = s.find(',', start);
    const std::string e = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (e != "flite" && e != "espeak") throw std::invalid_argument("'" + e + "': expected pulse or flite,espeak");
    out.push_back(e);
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto cfg = std::make_shared<transgesture::SynthConfig>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto skeleton = std::make_shared<std::string>();
  auto voices = std::make_shared<std::string>(default_voices());
  CLI::App* c = app.add_subcommand("synth", "Write a synthetic speech-and-gesture corpus (GENEA 2022 layout)");
  c->add_option("--out", *out, "Output directory (created)")->required();
  c->add_option("--seed", cfg->seed, "Random seed; the same seed gives the same bytes")->capture_default_str();
  c->add_option("--trn", cfg->trn_takes, "Training takes")->capture_default_str();
  c->add_option("--val", cfg->val_takes, "Validation takes")->capture_default_str();
  c->add_option("--tst", cfg->tst_takes, "Test takes (audio only)")->capture_default_str();
  c->add_option("--minutes", cfg->take_minutes, "Length of each take in minutes")->capture_default_str();
  c->add_option("--speakers", cfg->num_speakers, "Number of synthetic speakers")->capture_default_str();
  c->add_option("--emphasis-db", cfg->emphasis_db,
                "TTS voices: raise stressed vowels by this many dB, 0-12 (0 = as the engine speaks them)")
      ->capture_default_str();
  c->add_option("--listening", cfg->listening,
                "Chance that a pause is a listening stretch (4-12 s, arms at rest); 0 = none")
      ->capture_default_str();
  c->add_option("--voices", *voices,
                "Speech: TTS engines (flite, espeak; comma-separated; espeak is not byte-reproducible), or pulse (the pulse-train synthesiser)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& s) {
            try {
              parse_voices(s);
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
            return std::string();
          },
          "ENGINES"));
  c->add_option("--threads", cfg->threads, "Takes rendered in parallel (0 = all cores)")->capture_default_str();
  c->add_flag("--quiet", *quiet, "No progress output");
  c->add_option("--skeleton", *skeleton,
                "Write the motion on this BVH's skeleton (GENEA, Mixamo-, CMU- or Biovision-style), in its "
                "channel order and frame rate")
      ->check(CLI::ExistingFile);
  c->callback([cfg, out, quiet, skeleton, voices] {
    cfg->voices = parse_voices(*voices);
    std::unique_ptr<transgesture::Motion> target;
    if (!skeleton->empty()) {
      target = std::make_unique<transgesture::Motion>(transgesture::read_bvh(*skeleton));
      cfg->fps = target->FrameRate();  // the gestures are made at the target's rate
      if (!(cfg->fps >= 10 && cfg->fps <= 240))
        transgesture::fail(*skeleton, "frame rate " + std::to_string(cfg->fps) + " fps is outside synth's 10..240");
      transgesture::Retargeter check(transgesture::genea2022_rest_motion().skeleton, *target);  // fail before writing
    }
    transgesture::write_synth_corpus(*out, *cfg, !*quiet);
    if (target) transgesture::retarget_corpus(*out, *target, cfg->threads);
    if (!*quiet)
      std::fprintf(stderr, "synth: wrote %d trn, %d val, %d tst takes to %s\n", cfg->trn_takes, cfg->val_takes,
                   cfg->tst_takes, out->c_str());
  });
});
}  // namespace
