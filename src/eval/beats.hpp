// The field's objective measures beside FGD (definitions: docs/evaluation.md):
//   beat consistency (BEAT, Liu et al. 2022, as PantoMatrix's metric code computes it): mean
//     over audio beats of exp(−d²/2σ²), d the time to the nearest motion beat of a joint,
//     averaged over joints (a joint without beats counts 0); motion beats are local minima of
//     a joint's speed (central differences; strict over ±order frames, as scipy's
//     argrelextrema) where the speed is above threshold × the joint's reference mean speed
//     (a joint at rest has no beats);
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
  double threshold = 0.1;  // × the joint's mean speed: slower minima are rest, not beats (BEAT)
  void Validate() const;
};

// Frames t where speed[t] < speed[t ± k] for k = 1..order (indices clipped at the ends, so the
// first and last frames never qualify) and speed[t] > threshold.
std::vector<int64_t> speed_minima(const std::vector<double>& speed, int order, double threshold);

// Mean over audio beats of exp(−d²/2σ²), d = distance to the nearest motion beat (seconds);
// 0 when there are no motion beats. Throws Error when there are no audio beats.
double beat_alignment(const std::vector<double>& audio_times, const std::vector<double>& motion_times, double sigma);

// Per-joint speed [frames] of positions [frames, 3·joints]: central differences × fps (one-sided
// at the ends), the speed at frame t belongs to time t / fps.
std::vector<double> joint_speed(const FrameMatrix& positions, Eigen::Index joint, double fps);
// Mean speed of each joint over all frames of all clips (the threshold's reference).
std::vector<double> mean_joint_speeds(const std::vector<FrameMatrix>& clips, double fps);

// Beat consistency of positions [frames, 3·joints] at fps against audio beat times (seconds).
// ref_speed [joints]: each joint's reference mean speed (BEAT uses the dataset's; we use the
// ground truth's); null: the motion's own.
double beat_consistency(const FrameMatrix& positions, double fps, const std::vector<double>& audio_times,
                        const BeatConfig& config, const std::vector<double>* ref_speed = nullptr);

// L1div of one clip's positions [frames, dims].
double l1_diversity(const FrameMatrix& positions);

// First canonical correlation of x and y [frames, *] (same frame count). Constant columns are
// dropped (as GENEA's script does); the covariances get a ridge of 1e-8 × their mean variance
// so collinear joints do not make them singular. 0 when either side is constant.
double canonical_correlation(const FrameMatrix& x, const FrameMatrix& y);

}  // namespace transgesture
