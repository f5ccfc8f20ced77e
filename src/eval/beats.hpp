// The field's objective measures beside FGD (definitions: docs/evaluation.md):
//   beat consistency (BEAT, Liu et al. 2022): mean over audio beats of exp(−d²/2σ²), d the time
//     to the nearest motion beat of a joint, averaged over joints; motion beats are local minima
//     of a joint's speed (strict over ±order frames, as scipy's argrelextrema) whose speed is
//     above a threshold (a joint at rest has no beats);
//   L1 diversity (BEAT/EMAGE "L1div"): mean over frames of Σ_dims |p − clip mean pose|;
//   canonical correlation of positions with ground truth (GENEA 2022): the first canonical
//     correlation of the two [frames, dims] matrices.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "motion/skeleton.hpp"  // FrameMatrix

namespace transgesture {

struct BeatConfig {
  double sigma = 0.3;      // seconds (BEAT)
  int order = 7;           // frames either side of a local minimum (BEAT)
  double threshold = 1.0;  // cm/s: minima slower than this are a joint at rest, not a beat
  void Validate() const;
};

// Frames t where speed[t] < speed[t ± k] for k = 1..order (indices clipped at the ends, so the
// first and last frames never qualify) and speed[t] > threshold.
std::vector<int64_t> speed_minima(const std::vector<double>& speed, int order, double threshold);

// Mean over audio beats of exp(−d²/2σ²), d = distance to the nearest motion beat (seconds);
// 0 when there are no motion beats. Throws Error when there are no audio beats.
double beat_alignment(const std::vector<double>& audio_times, const std::vector<double>& motion_times, double sigma);

// Beat consistency of positions [frames, 3·joints] at fps against audio beat times (seconds):
// beat_alignment per joint (speed |p[t+1] − p[t]|·fps at time (t + 1) / fps), averaged over joints.
double beat_consistency(const FrameMatrix& positions, double fps, const std::vector<double>& audio_times,
                        const BeatConfig& config);

// L1div of one clip's positions [frames, dims].
double l1_diversity(const FrameMatrix& positions);

// First canonical correlation of x and y [frames, *] (same frame count). Constant columns are
// dropped (as GENEA's script does); the covariances get a ridge of 1e-8 × their mean variance
// so collinear joints do not make them singular. 0 when either side is constant.
double canonical_correlation(const FrameMatrix& x, const FrameMatrix& y);

}  // namespace transgesture
