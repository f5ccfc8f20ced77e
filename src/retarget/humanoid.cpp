// Unity's humanoid bones and the maps from skeleton joints to them.
#include "retarget/humanoid.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "motion/joint_sets.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

namespace {

std::vector<HumanBone> make_bones() {
  std::vector<HumanBone> b;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY(), forward = Eigen::Vector3d::UnitZ();
  auto add = [&](const std::string& name, int parent, Eigen::Vector3d dir, Eigen::Vector3d ref, bool req) {
    b.push_back({name, parent, -1, dir, ref, req});
    return int(b.size()) - 1;
  };
  auto chain = [&](int from, int to) { b[from].next = to; };
  const int hips = add("Hips", -1, up, forward, true);
  const int spine = add("Spine", hips, up, forward, true);
  const int chest = add("Chest", spine, up, forward, false);
  const int upper = add("UpperChest", chest, up, forward, false);
  const int neck = add("Neck", upper, up, forward, false);
  add("Head", neck, up, forward, true);
  for (int i : {hips, spine, chest, upper, neck}) chain(i, i + 1);
  for (int s = 0; s < 2; ++s) {
    const std::string side = s ? "Right" : "Left";
    const Eigen::Vector3d out(s ? -1.0 : 1.0, 0.0, 0.0);
    const int shoulder = add(side + "Shoulder", upper, out, forward, false);
    const int arm = add(side + "UpperArm", shoulder, out, forward, true);
    const int fore = add(side + "LowerArm", arm, out, forward, true);
    const int hand = add(side + "Hand", fore, out, forward, true);
    chain(shoulder, arm), chain(arm, fore), chain(fore, hand);
    const int upleg = add(side + "UpperLeg", hips, -up, forward, false);
    const int leg = add(side + "LowerLeg", upleg, -up, forward, false);
    const int foot = add(side + "Foot", leg, forward, up, false);
    const int toes = add(side + "Toes", foot, forward, up, false);
    chain(upleg, leg), chain(leg, foot), chain(foot, toes);
    for (const char* finger : {"Thumb", "Index", "Middle", "Ring", "Little"}) {
      int parent = hand;
      for (const char* part : {"Proximal", "Intermediate", "Distal"}) {
        const int f = add(side + finger + part, parent, out, forward, false);
        if (parent != hand) chain(parent, f);
        parent = f;
      }
    }
  }
  return b;
}

std::string required_list() {
  return "Hips, Spine, Head, LeftUpperArm, LeftLowerArm, LeftHand, RightUpperArm, RightLowerArm, RightHand";
}

bool is_below(const Skeleton& sk, int joint, int ancestor) {
  for (int j = sk.joints[joint].parent; j >= 0; j = sk.joints[j].parent)
    if (j == ancestor) return true;
  return false;
}

void set(HumanoidMap& m, const std::string& bone, int joint) {
  if (joint >= 0) m.joint[human_bone_index(bone)] = joint;
}

// The first of `names` (after the family prefix) that the skeleton has, or -1.
int find_any(const Skeleton& sk, const std::string& prefix, std::initializer_list<std::string> names) {
  for (const std::string& n : names)
    if (const int j = sk.Find(prefix + n); j >= 0 && !sk.joints[j].end_site) return j;
  return -1;
}

void map_side(HumanoidMap& m, const Skeleton& sk, const SkeletonRoles& r, int s) {
  const std::string side = s ? "Right" : "Left", lc = s ? "r" : "l";
  const SideRoles& sr = r.side[s];
  set(m, side + "Shoulder", sr.shoulder);
  set(m, side + "UpperArm", sr.arm);
  set(m, side + "LowerArm", sr.forearm);
  set(m, side + "Hand", sr.hand);
  static const char* fingers[] = {"Thumb", "Index", "Middle", "Ring", "Little"};
  static const char* parts[] = {"Proximal", "Intermediate", "Distal"};
  for (int f = 0; f < 5; ++f) {
    const std::vector<int>& c = sr.fingers[f];
    const size_t first = c.size() > 3 ? c.size() - 3 : 0;  // the last three: no metacarpals
    for (size_t k = first; k < c.size(); ++k) set(m, side + fingers[f] + parts[k - first], c[k]);
  }
  if (sr.leg.size() == 2) {
    set(m, side + "UpperLeg", sr.leg[0]);
    set(m, side + "LowerLeg", sr.leg[1]);
    set(m, side + "Foot", find_any(sk, r.prefix, {side + "Foot", "b_" + lc + "_foot", side + "Ankle"}));
    set(m, side + "Toes", find_any(sk, r.prefix, {side + "ToeBase", side + "Toe"}));
  }
}

}  // namespace

const std::vector<HumanBone>& human_bones() {
  static const std::vector<HumanBone> b = make_bones();
  return b;
}

int human_bone_index(const std::string& name) {
  const auto& b = human_bones();
  for (size_t i = 0; i < b.size(); ++i)
    if (b[i].name == name) return int(i);
  return -1;
}

int HumanoidMap::MappedParent(int bone) const {
  for (int p = human_bones()[bone].parent; p >= 0; p = human_bones()[p].parent)
    if (joint[p] >= 0) return p;
  return -1;
}

HumanoidMap builtin_humanoid_map(const Skeleton& sk, const std::string& option) {
  SkeletonRoles r;
  try {
    r = skeleton_roles(sk);
  } catch (const Error& e) {
    std::string msg = e.what();
    if (const size_t p = msg.find(". To use it"); p != std::string::npos) msg.resize(p);
    throw Error(msg + ". Write a humanoid map (HumanBodyBones name -> joint name, docs/retarget.md) and pass it with " + option);
  }
  HumanoidMap m{std::vector<int>(human_bones().size(), -1), "built-in " + r.family + " map"};
  set(m, "Hips", r.hips());
  const std::vector<int>& sp = r.spine;
  set(m, "Spine", sp[0]);
  if (sp.size() == 2) set(m, "Chest", sp[1]);
  if (sp.size() >= 3) set(m, "Chest", sp[sp.size() - 2]), set(m, "UpperChest", sp.back());
  if (!r.neck.empty()) set(m, "Neck", r.neck[0]);
  set(m, "Head", r.head);
  for (int s = 0; s < 2; ++s) map_side(m, sk, r, s);
  validate_humanoid_map(m, sk);
  return m;
}

HumanoidMap parse_humanoid_map(const std::string& text, const Skeleton& sk, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(source, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) fail(source, "must hold one JSON object of HumanBodyBones name -> joint name");
  HumanoidMap m{std::vector<int>(human_bones().size(), -1), source};
  std::vector<std::string> key_of(sk.joints.size());
  for (const auto& [key, value] : j.items()) {
    const std::string where = source + ": key '" + key + "'";
    const int bone = human_bone_index(key);
    if (bone < 0) {
      std::string nearest;
      int best = 1 << 30;
      for (const HumanBone& b : human_bones())
        if (const int d = edit_distance(key, b.name); d < best) best = d, nearest = b.name;
      fail(where, "not a humanoid bone name (Unity HumanBodyBones: Hips, Spine, Chest, UpperChest, Neck, Head, "
                  "LeftShoulder, LeftUpperArm, ..., LeftIndexProximal, ...); nearest: " + nearest);
    }
    if (value.is_null()) continue;
    if (!value.is_string()) fail(where, "must be a joint name (a string) or null");
    const std::string name = value.get<std::string>();
    int joint = -1;
    try {
      joint = sk.Require(name);
    } catch (const Error& e) {
      fail(where, e.what());
    }
    if (sk.joints[joint].end_site) fail(where, "'" + name + "' is an end site, not a joint");
    if (!key_of[joint].empty()) fail(where, "joint '" + name + "' is already mapped to '" + key_of[joint] + "'");
    key_of[joint] = key;
    m.joint[bone] = joint;
  }
  validate_humanoid_map(m, sk);
  return m;
}

HumanoidMap read_humanoid_map(const std::filesystem::path& path, const Skeleton& sk) {
  return parse_humanoid_map(read_file(path), sk, path.string());
}

HumanoidMap humanoid_map(const Skeleton& sk, const std::filesystem::path& path, const std::string& option) {
  return path.empty() ? builtin_humanoid_map(sk, option) : read_humanoid_map(path, sk);
}

void validate_humanoid_map(const HumanoidMap& m, const Skeleton& sk) {
  const auto& bones = human_bones();
  for (size_t b = 0; b < bones.size(); ++b) {
    if (bones[b].required && m.joint[b] < 0)
      fail(m.source, "maps no joint to the required bone '" + bones[b].name + "' (required: " + required_list() + ")");
    const int p = m.joint[b] >= 0 ? m.MappedParent(int(b)) : -1;
    if (p >= 0 && !is_below(sk, m.joint[b], m.joint[p]))
      fail(m.source + ": key '" + bones[b].name + "'", "joint '" + sk.joints[m.joint[b]].name +
                                                           "' is not below the joint of its parent bone '" +
                                                           bones[p].name + "' ('" + sk.joints[m.joint[p]].name + "')");
  }
}

}  // namespace transgesture
