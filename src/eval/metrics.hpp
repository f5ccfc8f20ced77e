// Objective evaluation of generated motion against ground truth: the TransGesture paper's
// Table 1 statistics on exponential maps and the GENEA 2022 numerical measures on world joint
// positions (average jerk, acceleration, Hellinger distance of speed histograms).
// Definitions and units: docs/evaluation.md.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/symmetry.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

struct EvalConfig {
  std::string joints = "upper-body";  // joint set (name or file) for the exp-map statistics
  double bin_width = 0.05;            // cm/s, speed histogram bins
  double fps = 30.0;                  // both motions are resampled to this rate first
  // Position measures use every joint that is not an end site (GENEA's choice: all joints);
  // true restricts them to the joint set above.
  bool positions_on_joint_set = false;
  double active_speed = 10.0;         // cm/s: a wrist faster than this gesticulates (symmetry.hpp)
  // Per-frame speech activity (1 = speech) of clip `name` with `frames` frames at fps, or an
  // empty vector when unknown; unset: no speech/silence split of the activity.
  std::function<std::vector<uint8_t>(const std::string& name, int frames)> speech;
  void Validate() const;  // throws Error naming the bad field
};

// Scalar summaries of one matrix of exp maps [frames, dims].
struct ExpmapStats {
  double mean = 0;  // over all frames and dims (radians)
  double std = 0;   // population std of each dim over time, averaged over dims (radians)
};
ExpmapStats expmap_stats(const FrameMatrix& expmaps);

// Per-joint finite-difference magnitudes on positions [frames, 3·joints]: mean over frames
// and joints of |Δ^k p| · fps^k (k = 2 acceleration, k = 3 jerk). 0 with too few frames.
double average_acceleration(const FrameMatrix& positions, double fps);
double average_jerk(const FrameMatrix& positions, double fps);
// |p[t+1] − p[t]| · fps for every frame step and joint (frame-major).
std::vector<double> joint_speeds(const FrameMatrix& positions, double fps);
// Hellinger distance between the normalised histograms of two samples, bins of `bin_width`
// from 0 to the larger maximum of both: sqrt(1 − Σ sqrt(p·q)), in [0, 1].
double hellinger_distance(const std::vector<double>& a, const std::vector<double>& b, double bin_width);

struct EvalMetrics {
  std::string name;  // file stem, or "overall"
  int frames = 0;    // aligned frames at EvalConfig::fps
  ExpmapStats pred, gt;
  double mean_abs_diff = 0, std_abs_diff = 0, std_ratio = 0;  // |pred − gt|, pred.std / gt.std
  double pred_jerk = 0, gt_jerk = 0;                          // cm/s³
  double pred_accel = 0, gt_accel = 0;                        // cm/s²
  double hellinger_speed = 0;
  SymmetryMetrics symmetry;                                   // arm symmetry and activity
  nlohmann::json to_json() const;
};

struct EvalReport {
  std::vector<EvalMetrics> clips;
  EvalMetrics overall;  // pooled over all aligned frames of all clips (see docs/evaluation.md)
  std::vector<std::string> unmatched_pred, unmatched_gt;  // stems without a partner
  std::vector<std::string> warnings;                      // e.g. frame counts aligned
  nlohmann::json to_json() const;
  std::string table() const;  // readable text table
};

// Evaluates named pairs (pred, gt) and pools them into `overall`. Motions at another rate are
// resampled to config.fps; differing frame counts are cut to the shorter with a warning.
EvalReport evaluate_motions(const std::vector<std::string>& names, const std::vector<Motion>& preds,
                            const std::vector<Motion>& gts, const EvalConfig& config);

// Files or folders of .bvh files. Two files are one pair whatever their stems; otherwise
// files are matched by stem (unmatched stems are reported); no match at all is an Error.
EvalReport evaluate_paths(const std::filesystem::path& pred, const std::filesystem::path& gt,
                          const EvalConfig& config);

}  // namespace transgesture
