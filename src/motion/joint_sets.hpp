// Skeleton families and the roles of their joints: which joint is the hips, the spine, the
// neck, the head, each side's shoulder (clavicle), upper arm, forearm, hand and finger chains,
// and the legs. The named joint sets (upper-body, upper-body-fingers, full-body) are built
// from the roles, so they resolve on every known family; the same roles drive retargeting.
//
// Families (names matched exactly, after a common prefix such as "mixamorig:"):
//   GENEA 2022       body_world, b_root, b_spine0..3, b_l_shoulder, b_l_arm, b_l_arm_twist, ...
//   Mixamo-style     Hips, Spine, Spine1.., Neck, Neck1, Head, LeftShoulder, LeftArm,
//                    LeftForeArm, LeftHand, LeftHandThumb1.., LeftUpLeg, LeftLeg (BEAT, ZEGGS)
//   CMU-style        Hips, LowerBack, Spine, Spine1, Neck, Neck1, Head, LeftShoulder, LeftArm,
//                    LeftForeArm, LeftHand, LeftFingerBase, LeftHandIndex1, LThumb, LeftUpLeg
//   Biovision-style  Hips, Chest, Chest2.., Neck, Head, LeftCollar, LeftShoulder (upper arm),
//                    LeftElbow, LeftWrist, LeftHip, LeftKnee
#pragma once
#include <array>
#include <string>
#include <vector>

#include "transgesture/bvh.hpp"

namespace transgesture {

struct SideRoles {
  int shoulder = -1, arm = -1, arm_twist = -1, forearm = -1, forearm_twist = -1, hand = -1;
  std::array<std::vector<int>, 5> fingers;  // thumb, index, middle, ring, pinky; base to tip
  std::vector<int> leg;                     // upper leg, lower leg
};

struct SkeletonRoles {
  std::string family;        // "GENEA 2022", "Mixamo-style", "CMU-style", "Biovision-style"
  std::string prefix;        // common name prefix, e.g. "mixamorig:" (often empty)
  std::vector<int> root;     // from the file's root down to the hips (the last entry)
  std::vector<int> spine;    // hips to chest, at least one
  std::vector<int> neck;     // may be empty
  int head = -1;
  std::array<SideRoles, 2> side;  // left, right
  int hips() const { return root.back(); }
};

// The family and roles of a skeleton. Throws Error when no family matches (listing the
// joints found and pointing to --joints FILE) or a family's required joint is missing.
SkeletonRoles skeleton_roles(const Skeleton& skeleton);

// Joint indices of a named set (upper-body, upper-body-fingers, full-body) on any family:
// the spine, then per side (left, right) shoulder, arm, [arm twist], forearm, [wrist twist],
// hand, then the neck and the head; -fingers appends per side the finger chains; full-body
// puts the root chain and per side the upper and lower leg first.
std::vector<int> family_joint_set(const Skeleton& skeleton, const std::string& set);

}  // namespace transgesture
