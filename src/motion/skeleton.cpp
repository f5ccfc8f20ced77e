// Skeleton queries, forward kinematics and joint sets.
#include "motion/skeleton.hpp"

#include "motion/joint_sets.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

int Skeleton::NumChannels() const {
  int n = 0;
  for (const Joint& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

int Skeleton::Find(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

int Skeleton::Require(const std::string& name) const {
  const int i = Find(name);
  if (i >= 0) return i;
  std::vector<std::pair<int, std::string>> near;
  for (const Joint& j : joints) near.emplace_back(edit_distance(name, j.name), j.name);
  std::stable_sort(near.begin(), near.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::string msg = "no joint named '" + name + "'";
  if (!near.empty()) msg += "; nearest:";
  for (size_t k = 0; k < near.size() && k < 3; ++k) msg += (k ? ", " : " ") + near[k].second;
  fail("skeleton", msg);
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diag = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

ChannelLayout channel_layout(const Joint& joint) {
  ChannelLayout l;
  for (size_t c = 0; c < joint.channels.size(); ++c) {
    const int col = joint.first_channel + static_cast<int>(c);
    const int axis = static_cast<int>(joint.channels[c]) % 3;
    if (is_rotation(joint.channels[c])) {
      l.rot_col[l.num_rot] = col;
      l.order[l.num_rot] = axis;
      ++l.num_rot;
    } else {
      l.pos_col[axis] = col;
    }
  }
  return l;
}

Eigen::Matrix3d local_rotation(const ChannelLayout& l, const double* frame) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int i = 0; i < l.num_rot; ++i) r = r * axis_rotation(l.order[i], frame[l.rot_col[i]] * kDeg);
  return r;
}

Eigen::Vector3d local_translation(const Joint& joint, const ChannelLayout& l, const double* frame) {
  Eigen::Vector3d t(joint.offset[0], joint.offset[1], joint.offset[2]);
  for (int a = 0; a < 3; ++a)
    if (l.pos_col[a] >= 0) t[a] = frame[l.pos_col[a]];
  return t;
}

ForwardKinematics::ForwardKinematics(const Skeleton& skeleton)
    : skeleton_(skeleton), positions_(skeleton.joints.size()), rotations_(skeleton.joints.size()) {
  for (const Joint& j : skeleton.joints) layouts_.push_back(channel_layout(j));
}

void ForwardKinematics::compute(const double* frame) {
  for (size_t i = 0; i < skeleton_.joints.size(); ++i) {
    const Joint& j = skeleton_.joints[i];
    const Eigen::Vector3d t = local_translation(j, layouts_[i], frame);
    const Eigen::Matrix3d r = local_rotation(layouts_[i], frame);
    if (j.parent < 0) {
      positions_[i] = t;
      rotations_[i] = r;
    } else {
      positions_[i] = positions_[j.parent] + rotations_[j.parent] * t;
      rotations_[i] = rotations_[j.parent] * r;
    }
  }
}

FrameMatrix joint_positions(const Motion& motion) {
  const int n = static_cast<int>(motion.skeleton.joints.size());
  FrameMatrix out(motion.num_frames, 3 * n);
  ForwardKinematics fk(motion.skeleton);
  for (int f = 0; f < motion.num_frames; ++f) {
    fk.compute(motion.Frame(f));
    for (int j = 0; j < n; ++j) out.block<1, 3>(f, 3 * j) = fk.positions()[j].transpose();
  }
  return out;
}

namespace {
std::vector<std::string> upper_body() {
  std::vector<std::string> s = {"b_spine0", "b_spine1", "b_spine2", "b_spine3"};
  for (const char* side : {"b_l_", "b_r_"})
    for (const char* j : {"shoulder", "arm", "arm_twist", "forearm", "wrist_twist", "wrist"})
      s.push_back(std::string(side) + j);
  s.push_back("b_neck0");
  s.push_back("b_head");
  return s;
}

std::vector<std::string> upper_body_fingers() {
  std::vector<std::string> s = upper_body();
  for (const char* side : {"b_l_", "b_r_"}) {
    for (int k = 0; k <= 3; ++k) s.push_back(std::string(side) + "thumb" + std::to_string(k));
    for (const char* f : {"index", "middle", "ring", "pinky"})
      for (int k = 1; k <= 3; ++k) s.push_back(std::string(side) + f + std::to_string(k));
  }
  return s;
}

std::vector<std::string> full_body() {
  std::vector<std::string> s = {"body_world", "b_root", "b_l_upleg", "b_l_leg", "b_r_upleg", "b_r_leg"};
  for (const std::string& n : upper_body()) s.push_back(n);
  return s;
}
}  // namespace

const std::vector<std::string>& joint_set_names() {
  static const std::vector<std::string> names = {"upper-body", "upper-body-fingers", "full-body", "all"};
  return names;
}

const std::vector<std::string>& named_joint_set(const std::string& name) {
  static const std::vector<std::string> ub = upper_body(), ubf = upper_body_fingers(), fb = full_body();
  if (name == "upper-body") return ub;
  if (name == "upper-body-fingers") return ubf;
  if (name == "full-body") return fb;
  fail("joint set '" + name + "'", "not a named set (upper-body, upper-body-fingers, full-body)");
}

std::vector<int> resolve_joint_names(const Skeleton& skeleton, const std::vector<std::string>& names,
                                     const std::string& where) {
  std::vector<int> idx;
  for (const std::string& n : names) {
    int i;
    try {
      i = skeleton.Require(n);
    } catch (const Error& e) {
      fail(where, e.what());
    }
    if (skeleton.joints[i].end_site) fail(where, "'" + n + "' is an end site, which has no rotation");
    if (std::find(idx.begin(), idx.end(), i) != idx.end()) fail(where, "joint '" + n + "' listed twice");
    idx.push_back(i);
  }
  if (idx.empty()) fail(where, "the joint set is empty");
  return idx;
}

std::vector<int> resolve_joint_set(const Skeleton& skeleton, const std::string& spec) {
  if (spec == "all") {
    std::vector<int> idx;
    for (size_t i = 0; i < skeleton.joints.size(); ++i)
      if (!skeleton.joints[i].end_site) idx.push_back(static_cast<int>(i));
    return idx;
  }
  const auto& known = joint_set_names();
  if (std::find(known.begin(), known.end(), spec) != known.end()) {
    std::vector<int> idx;
    try {
      idx = family_joint_set(skeleton, spec);  // by the skeleton's family (joint_sets.hpp)
    } catch (const Error& e) {
      fail("joint set " + spec, e.what());
    }
    std::vector<std::string> names;
    for (int i : idx) names.push_back(skeleton.joints[i].name);
    return resolve_joint_names(skeleton, names, "joint set " + spec);
  }
  if (!std::filesystem::is_regular_file(spec))
    fail("joint set '" + spec + "'", "neither a named set (upper-body, upper-body-fingers, full-body, all) "
                "nor a readable file");
  std::istringstream in(read_file(spec));
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    const size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const size_t e = line.find_last_not_of(" \t\r");
    names.push_back(line.substr(b, e - b + 1));
  }
  return resolve_joint_names(skeleton, names, spec);
}

}  // namespace transgesture
