// Rows of the field's measures for a set of motions against ground truth, and the baselines
// that give them meaning (docs/evaluation.md): ground truth against itself (the other half of
// the clips), the mean pose, ground truth shifted in time, and mismatched motion (another
// clip's ground truth on this clip's audio, GENEA 2023's "mismatched" control). FGD is added by
// the fgd module (it needs a trained extractor); everything else is here.
#pragma once
#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/beats.hpp"

namespace transgesture {

struct MotionSet {
  std::string name;
  std::vector<FrameMatrix> clips;  // positions [frames, 3·joints], in the ground truth's clip order
};

// The mean pose (every frame the mean over all ground-truth frames), ground truth rolled by
// shift_seconds (circularly, per clip) and mismatched motion (clip i gets clip i+1's ground
// truth, repeated or cut to length; one clip: itself rolled by half its length).
std::vector<MotionSet> baseline_sets(const std::vector<FrameMatrix>& gt, double fps, double shift_seconds);

struct FieldRow {
  std::string name;
  double fgd = NAN, fgd_raw = NAN;  // filled by the fgd module
  double beat = NAN;                // beat consistency (NaN without audio)
  double l1div = NAN;               // L1 diversity (cm)
  double cca = NAN;                 // first canonical correlation with the ground truth
  nlohmann::json to_json() const;
};

// Measures of `set` against `gt` (same clip order, frame counts already aligned).
// audio_beats[i]: audio beat times of clip i (empty vector: no audio, beat stays NaN);
// with_cca false leaves cca NaN (ground truth against itself).
FieldRow field_row(const MotionSet& set, const std::vector<FrameMatrix>& gt,
                   const std::vector<std::vector<double>>& audio_beats, double fps, const BeatConfig& beat,
                   bool with_cca = true);

// Readable table of rows; `note` (e.g. the extractor line) is printed under it.
std::string field_table(const std::vector<FieldRow>& rows, const std::string& note);

}  // namespace transgesture
