// Motion features: exponential maps of a joint set's local rotations, frame-rate
// conversion, per-dimension normalisation, and the inverse path back to full BVH frames.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

// [frames, 3·joints] rotation vectors (radians) of the joints' local rotations, in the given
// joint order, made continuous over time (see fix_expmap_continuity).
FrameMatrix motion_expmaps(const Motion& motion, const std::vector<int>& joints);

// Converts to `target_fps`. When the source/target ratio is within 0.1% of an integer k
// (rounded frame times such as 0.008333 for 120 fps), every k-th frame is taken and the
// frame time becomes k times the source's; otherwise frames are interpolated at t = i/target_fps:
// positions linearly, 3-channel rotations by slerp (converted back to the joint's own Euler
// order), joints with fewer rotation channels linearly. Same rate: a copy.
Motion resample_motion(const Motion& motion, double target_fps);

// Per-dimension normalisation z = (y − mean) / scale with scale = max|y − mean| over the
// training data, which maps the training data into [−1, 1]. The scale is at least
// kMinNormScale, so a dimension that is (nearly) constant in training stays (nearly) constant
// when the network's output is mapped back, instead of amplifying its errors.
inline constexpr double kMinNormScale = 1e-6;

struct NormStats {
  std::vector<double> mean;
  std::vector<double> scale;

  size_t dims() const { return mean.size(); }
  void Validate() const;  // equal sizes, finite means, positive finite scales
  FrameMatrix normalize(const FrameMatrix& y) const;
  FrameMatrix denormalize(const FrameMatrix& z) const;
  nlohmann::json to_json() const;  // {"mean": [...], "scale": [...]}
  static NormStats from_json(const nlohmann::json& j, const std::string& where);
};
NormStats fit_norm_stats(const std::vector<FrameMatrix>& data);

// Where the channels the model does not predict come from.
enum class TemplatePose { RestFrame, Mean };
// One frame of values: frame 0 (RestFrame) or the per-channel mean over all frames (Mean).
std::vector<double> template_frame(const Motion& motion, TemplatePose pose);

// Builds a motion from predicted exp maps: each selected joint's rotation becomes Euler
// angles in that joint's own channel order (it must have 3 rotation channels); every other
// channel is copied from `template_values`. Angles are unwrapped by multiples of 360° to stay
// closest to the previous frame (to the template for frame 0), so curves have no jumps.
Motion motion_from_expmaps(const Skeleton& skeleton, const std::vector<double>& template_values,
                           const std::vector<int>& joints, const FrameMatrix& expmaps, double frame_time);

}  // namespace transgesture
