// The synthetic corpus on another skeleton: motion on the GENEA 2022 skeleton retargeted by
// joint roles (motion/joint_sets.hpp) onto any skeleton whose family is known.
//
// Each mapped target joint takes the world orientation of its source joint, carried into the
// target's frame (facing and up from the rest poses) and corrected by the rotation between
// the two rest-pose bone directions (so a target whose rest pose is an A-pose still follows a
// T-pose source). Unmapped joints stay at rest (rotation 0); the root moves by the source
// hips' displacement scaled by the ratio of hips-to-head heights, from the target file's
// first-frame placement. The output keeps the target's hierarchy, channel order, offsets and
// frame time.
#pragma once
#include <filesystem>
#include <memory>

#include "transgesture/bvh.hpp"

namespace transgesture {

class Retargeter {
 public:
  // `target`: the skeleton file (its frame 0 gives the root placement, its frame time the
  // output's). Throws Error when either skeleton's family or required joints are missing.
  Retargeter(const Skeleton& source, const Motion& target);
  ~Retargeter();
  Motion apply(const Motion& source_motion) const;  // same frame count as the input

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Rewrites every DIR/{trn,val}/bvh/*.bvh of a synthetic corpus on the target skeleton.
void retarget_corpus(const std::filesystem::path& dir, const Motion& target, int threads);

}  // namespace transgesture
