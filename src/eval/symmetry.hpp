// Symmetry and activity of the arms (the TransGesture paper's own critique: gestures "somewhat
// too symmetric", gesticulation in listening stretches): correlation of left and right wrist
// speed and height over time, and the fraction of frames with gesticulation (a wrist faster
// than a threshold) during speech and during silence. Definitions: docs/evaluation.md.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

// Measures of one motion (NaN where undefined: no wrists, constant signal, no such frames).
struct ArmMeasures {
  double speed_corr = NAN;      // Pearson correlation of left and right wrist speed over time
  double height_corr = NAN;     // the same for wrist height (world Y)
  double active = NAN;          // fraction of frames with gesticulation (all frames)
  double active_speech = NAN;   // ... among speech frames
  double active_silence = NAN;  // ... among silent frames
};
struct SymmetryMetrics {
  ArmMeasures pred, gt;
  int speech_frames = 0, silence_frames = 0;  // 0 and 0: no speech activity given
  nlohmann::json to_json() const;
};

// Pearson correlation of two equally long series; NaN when either is constant or shorter than 2.
double pearson(const std::vector<double>& a, const std::vector<double>& b);
// Left and right wrist joints by name (GENEA b_l_wrist, Mixamo/CMU LeftHand, ...); -1 if absent.
int find_wrist(const Skeleton& s, bool left);
// Wrist speed (cm/s, |Δp|·fps, the first frame repeats the second's) and height of one wrist.
void wrist_tracks(const FrameMatrix& positions, int joint, double fps, std::vector<double>& speed,
                  std::vector<double>& height);
// A frame gesticulates when either wrist is faster than `active_speed` (cm/s).
// `speech` (may be empty) is per frame, 1 = speech, as long as the motion.
ArmMeasures arm_measures(const Motion& m, const std::vector<uint8_t>& speech, double active_speed);
SymmetryMetrics symmetry_metrics(const Motion& pred, const Motion& gt, const std::vector<uint8_t>& speech,
                                 double active_speed);

struct EvalReport;
// Readable rows (per clip and overall) of the report's symmetry measures, pred / gt.
std::string symmetry_table(const EvalReport& report);

// Overall over clips: correlations frame-weighted means of the clips', activities pooled over frames.
struct SymmetryPool {
  double w = 0, sums[2][2] = {{0, 0}, {0, 0}}, wc[2][2] = {{0, 0}, {0, 0}};
  double act[2][3] = {{0, 0, 0}, {0, 0, 0}};  // active frames: all, speech, silence
  double frames = 0, speech = 0, silence = 0;
  void add(const SymmetryMetrics& m, int frames);
  SymmetryMetrics overall() const;
};

}  // namespace transgesture
