// Skeleton helpers on top of bvh.hpp: where each joint's channels sit in a frame, local
// rotations, forward kinematics (world positions of every joint and end site) and the
// named joint sets used for motion features.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "motion/rotation.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

// Row-major [frames, dims] matrix: the layout of frame-per-row features and .npy files.
using FrameMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Frame columns of one joint's channels.
struct ChannelLayout {
  std::array<int, 3> pos_col{-1, -1, -1};  // column of X/Y/Zposition, -1 if absent
  int num_rot = 0;                          // number of rotation channels (0..3)
  std::array<int, 3> rot_col{-1, -1, -1};  // column of the i-th rotation channel, in channel order
  EulerOrder order{0, 0, 0};                // axis of the i-th rotation channel
};
ChannelLayout channel_layout(const Joint& joint);

// Local rotation of a joint in one frame: the product of its rotation channels in channel
// order (identity for joints without rotation channels).
Eigen::Matrix3d local_rotation(const ChannelLayout& layout, const double* frame);

// Local translation: OFFSET, with each component replaced by its position channel if present.
Eigen::Vector3d local_translation(const Joint& joint, const ChannelLayout& layout, const double* frame);

// World transforms of every joint (end sites included) for one frame. Buffers are allocated
// once in the constructor; compute() does not allocate.
class ForwardKinematics {
 public:
  explicit ForwardKinematics(const Skeleton& skeleton);
  void compute(const double* frame);
  const std::vector<Eigen::Vector3d>& positions() const { return positions_; }
  const std::vector<Eigen::Matrix3d>& rotations() const { return rotations_; }

 private:
  const Skeleton& skeleton_;
  std::vector<ChannelLayout> layouts_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Matrix3d> rotations_;
};

// [frames, 3·joints] world positions of every joint and end site, in file order.
FrameMatrix joint_positions(const Motion& motion);

// Named joint sets: "upper-body" (default, the paper's 18 joints), "upper-body-fingers",
// "full-body", "all" (every joint that is not an end site, in file order). The first three
// resolve by skeleton family (GENEA 2022, Mixamo-, CMU-, Biovision-style: joint_sets.hpp).
const std::vector<std::string>& joint_set_names();
// The GENEA 2022 joint names of a named set other than "all"; throws Error for unknown names.
const std::vector<std::string>& named_joint_set(const std::string& name);

// Resolves a set name or a file with one joint name per line (blank lines and lines
// starting with '#' ignored) to joint indices. Names must match exactly; unknown names are
// an Error listing the nearest names, duplicates an Error too.
std::vector<int> resolve_joint_set(const Skeleton& skeleton, const std::string& spec);
std::vector<int> resolve_joint_names(const Skeleton& skeleton, const std::vector<std::string>& names,
                                     const std::string& where);

// Levenshtein distance, used to suggest names.
int edit_distance(const std::string& a, const std::string& b);

}  // namespace transgesture
