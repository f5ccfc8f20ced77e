// `transgesture evaluate`: Table 1 exp-map statistics and GENEA 2022 numerical measures of
// predicted BVH files against ground truth (files or folders matched by stem).
#include <cstdio>
#include <memory>
#include <string>

#include "audio/vad.hpp"
#include "eval/metrics.hpp"
#include "fgd/field_report.hpp"
#include "registry.hpp"
#include "util/fileio.hpp"

namespace {

struct Args {
  std::string pred, gt, json, speech;
  transgesture::EvalConfig config;
  transgesture::fgd::FieldOptions field;  // --fgd / --audio / --baselines
  bool any_field() const { return !field.extractor.empty() || !field.audio.empty() || field.baselines; }
};

void run(Args a) {
  if (!a.speech.empty())  // speech activity of each clip from its tsv or WAV (docs/evaluation.md)
    a.config.speech = [dir = a.speech, fps = a.config.fps](const std::string& stem, int frames) {
      auto s = transgesture::find_speech_activity(dir, stem, frames, fps);
      if (s.empty()) std::fprintf(stderr, "warning: no %s.tsv or %s.wav in %s: no speech/silence split\n", stem.c_str(), stem.c_str(), dir.c_str());
      return s;
    };
  const transgesture::EvalReport rep = transgesture::evaluate_paths(a.pred, a.gt, a.config);
  for (const std::string& w : rep.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::fputs(rep.table().c_str(), stdout);
  nlohmann::json j = rep.to_json();
  if (a.any_field()) {
    transgesture::fgd::FieldOptions f = a.field;
    f.joints = a.config.joints;
    const transgesture::fgd::FieldReport fr = transgesture::fgd::field_report_paths(a.pred, a.gt, f);
    for (const std::string& w : fr.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    std::fputs(("\n" + fr.table()).c_str(), stdout);
    j["field"] = fr.to_json();
  }
  if (!a.json.empty()) {
    transgesture::write_file_atomic(a.json, j.dump(2) + "\n");
    std::printf("wrote %s\n", a.json.c_str());
  }
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand("evaluate", "Compare predicted BVH motion with ground truth (Table 1 + GENEA measures)");
  c->add_option("--pred", a->pred, "Predicted BVH file or folder")->required();
  c->add_option("--gt", a->gt, "Ground-truth BVH file or folder (matched by file stem)")->required();
  c->add_option("--json", a->json, "Also write every number to this JSON file");
  c->add_option("--joints", a->config.joints,
                "Joint set for the exp-map statistics: upper-body (default), upper-body-fingers, full-body, all, or a file");
  c->add_option("--bin-width", a->config.bin_width, "Speed histogram bin width in cm/s (default 0.05)");
  c->add_flag("--positions-on-joint-set", a->config.positions_on_joint_set,
              "Position measures on the joint set only (default: every joint that is not an end site)");
  c->add_option("--fgd", a->field.extractor, "FGD extractor (fgd train): adds FGD on its features and on raw positions");
  c->add_option("--audio", a->field.audio, "Folder of <stem>.wav for beat consistency (default: GT/../wav when --fgd/--baselines)");
  c->add_flag("--baselines", a->field.baselines, "Also score the baselines: mean pose, shifted and mismatched ground truth");
  c->add_option("--speech", a->speech,
                "Folder with each clip's speech: STEM.tsv (GENEA word timings) or STEM.wav (voice-activity "
                "detector), or tsv/ and wav/ subfolders, e.g. a GENEA split folder; splits the activity measures")
      ->check(CLI::ExistingDirectory);
  c->add_option("--active-speed", a->config.active_speed, "Wrist speed (cm/s) above which a frame gesticulates (default 10)");
  c->callback([a] { run(*a); });
});

}  // namespace
