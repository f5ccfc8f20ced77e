// `evaluate --fgd/--audio/--baselines`: the field's measures (FGD, beat consistency, L1
// diversity, canonical correlation) for predicted motion and for the baselines, in one table.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/field.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture::fgd {

struct FieldOptions {
  std::filesystem::path extractor;  // FGD extractor file; empty: no FGD
  std::filesystem::path audio;      // folder of <stem>.wav; empty: GT/../wav if it exists
  bool baselines = false;
  std::string joints = "upper-body";  // joints of beat consistency, diversity and CCA
  double fps = 30.0;
  BeatConfig beat;
  double shift_seconds = 3.0;  // the shifted-ground-truth baseline
};

struct FieldReport {
  std::vector<FieldRow> rows;
  std::string extractor_line;  // FgdExtractor::describe(), empty without FGD
  nlohmann::json extractor = nullptr;
  std::vector<std::string> warnings;
  nlohmann::json to_json() const;
  std::string table() const;
};

// Named pairs of motions; audio_beats[i] empty when clip i has no audio.
FieldReport field_report(const std::vector<std::string>& names, const std::vector<Motion>& preds,
                         const std::vector<Motion>& gts, const std::vector<std::vector<double>>& audio_beats,
                         const FieldOptions& options);

// Files or folders matched by stem as `evaluate` matches them; audio from options.audio.
FieldReport field_report_paths(const std::filesystem::path& pred, const std::filesystem::path& gt,
                               const FieldOptions& options);

// Onset times (seconds) of a WAV file, by the MFCC front end's spectral flux.
std::vector<double> audio_beat_times(const std::filesystem::path& wav);

}  // namespace transgesture::fgd
