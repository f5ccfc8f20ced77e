// Skeleton families as tables of name templates; see joint_sets.hpp. In a template "{Side}"
// stands for Left/Right, "{S}" for L/R and "{s}" for l/r; a leading '?' marks a joint that
// may be absent.
#include "motion/joint_sets.hpp"

#include <algorithm>
#include <optional>

#include "transgesture/error.hpp"

namespace transgesture {

namespace {

using Names = std::vector<const char*>;

struct FamilySpec {
  const char* family;
  Names detect_all, detect_any;  // left-side templates that identify the family
  Names root, spine, neck;
  const char* head;
  const char *shoulder, *arm, *arm_twist, *forearm, *forearm_twist, *hand;
  std::array<Names, 5> fingers;
  Names leg;
};

const std::vector<FamilySpec>& families() {
  static const std::vector<FamilySpec> f = {
      {"GENEA 2022", {"b_spine0", "b_head", "b_{s}_wrist"}, {},
       {"?body_world", "b_root"}, {"b_spine0", "b_spine1", "b_spine2", "b_spine3"}, {"b_neck0"}, "b_head",
       "b_{s}_shoulder", "b_{s}_arm", "?b_{s}_arm_twist", "b_{s}_forearm", "?b_{s}_wrist_twist", "b_{s}_wrist",
       {Names{"?b_{s}_thumb0", "?b_{s}_thumb1", "?b_{s}_thumb2", "?b_{s}_thumb3"},
        Names{"?b_{s}_index1", "?b_{s}_index2", "?b_{s}_index3"},
        Names{"?b_{s}_middle1", "?b_{s}_middle2", "?b_{s}_middle3"},
        Names{"?b_{s}_ring1", "?b_{s}_ring2", "?b_{s}_ring3"},
        Names{"?b_{s}_pinky1", "?b_{s}_pinky2", "?b_{s}_pinky3"}},
       {"?b_{s}_upleg", "?b_{s}_leg"}},
      {"CMU-style", {"Hips", "{Side}ForeArm"}, {"LowerBack", "{S}Thumb", "{Side}FingerBase", "{S}HipJoint"},
       {"Hips"}, {"?LowerBack", "?Spine", "?Spine1"}, {"?Neck", "?Neck1"}, "Head",
       "?{Side}Shoulder", "{Side}Arm", nullptr, "{Side}ForeArm", nullptr, "{Side}Hand",
       {Names{"?{S}Thumb"}, Names{"?{Side}FingerBase", "?{Side}HandIndex1"}, Names{}, Names{}, Names{}},
       {"?{Side}UpLeg", "?{Side}Leg"}},
      {"Biovision-style", {"Hips", "{Side}Collar", "{Side}Elbow"}, {},
       {"Hips"}, {"?Chest", "?Chest2", "?Chest3", "?Chest4"}, {"?Neck"}, "Head",
       "?{Side}Collar", "{Side}Shoulder", nullptr, "{Side}Elbow", nullptr, "{Side}Wrist",
       {Names{}, Names{}, Names{}, Names{}, Names{}},
       {"?{Side}Hip", "?{Side}Knee"}},
      {"Mixamo-style", {"Hips", "{Side}ForeArm", "{Side}Arm"}, {},
       {"Hips"}, {"?Spine", "?Spine1", "?Spine2", "?Spine3", "?Spine4"}, {"?Neck", "?Neck1", "?Neck2"}, "Head",
       "?{Side}Shoulder", "{Side}Arm", nullptr, "{Side}ForeArm", nullptr, "{Side}Hand",
       {Names{"?{Side}HandThumb1", "?{Side}HandThumb2", "?{Side}HandThumb3"},
        Names{"?{Side}HandIndex", "?{Side}HandIndex1", "?{Side}HandIndex2", "?{Side}HandIndex3"},
        Names{"?{Side}HandMiddle", "?{Side}HandMiddle1", "?{Side}HandMiddle2", "?{Side}HandMiddle3"},
        Names{"?{Side}HandRing", "?{Side}HandRing1", "?{Side}HandRing2", "?{Side}HandRing3"},
        Names{"?{Side}HandPinky", "?{Side}HandPinky1", "?{Side}HandPinky2", "?{Side}HandPinky3"}},
       {"?{Side}UpLeg", "?{Side}Leg"}},
  };
  return f;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
}

// A template filled in for one side (0 = left, 1 = right), without its '?' marker.
std::string expand(const char* tmpl, int side) {
  std::string s = tmpl[0] == '?' ? tmpl + 1 : tmpl;
  replace_all(s, "{Side}", side ? "Right" : "Left");
  replace_all(s, "{S}", side ? "R" : "L");
  replace_all(s, "{s}", side ? "r" : "l");
  return s;
}

struct Finder {
  const Skeleton& sk;
  const FamilySpec& spec;
  std::string prefix;

  int find(const char* tmpl, int side = 0) const {
    const int i = sk.Find(prefix + expand(tmpl, side));
    return i >= 0 && !sk.joints[i].end_site ? i : -1;
  }
  // A required joint, or -1 for an absent optional one.
  int role(const char* tmpl, int side = 0) const {
    if (!tmpl) return -1;
    const int i = find(tmpl, side);
    if (i < 0 && tmpl[0] != '?')
      fail("skeleton (" + std::string(spec.family) + ")", "has no joint named '" + prefix + expand(tmpl, side) + "'");
    return i;
  }
  std::vector<int> chain(const Names& names, int side = 0) const {
    std::vector<int> out;
    for (const char* n : names)
      if (const int i = role(n, side); i >= 0) out.push_back(i);
    return out;
  }
  bool matches() const {
    for (int side = 0; side < 2; ++side)
      for (const char* n : spec.detect_all)
        if (find(n, side) < 0) return false;
    if (spec.detect_any.empty()) return true;
    return std::any_of(spec.detect_any.begin(), spec.detect_any.end(), [&](const char* n) { return find(n) >= 0; });
  }
};

// The family whose identifying joints are all present, with the prefix the names share.
std::optional<Finder> detect(const Skeleton& sk) {
  for (const FamilySpec& spec : families()) {
    const std::string anchor = expand(spec.detect_all.back(), 0);
    for (const Joint& j : sk.joints) {
      if (j.end_site || j.name.size() < anchor.size() || j.name.compare(j.name.size() - anchor.size(), anchor.size(), anchor))
        continue;
      Finder f{sk, spec, j.name.substr(0, j.name.size() - anchor.size())};
      if (f.matches()) return f;
    }
  }
  return std::nullopt;
}

[[noreturn]] void unknown_skeleton(const Skeleton& sk) {
  std::string names;
  for (const Joint& j : sk.joints)
    if (!j.end_site) names += (names.empty() ? "" : ", ") + j.name;
  fail("skeleton",
       "not a known skeleton family (GENEA 2022, Mixamo-style as in BEAT and ZEGGS, CMU-style, "
       "Biovision-style); its joints are: " + names +
           ". To use it, write the joints to a file, one name per line, and pass --joints FILE");
}

}  // namespace

SkeletonRoles skeleton_roles(const Skeleton& sk) {
  const std::optional<Finder> found = detect(sk);
  if (!found) unknown_skeleton(sk);
  const Finder& f = *found;
  const FamilySpec& spec = f.spec;
  SkeletonRoles r;
  r.family = spec.family;
  r.prefix = f.prefix;
  r.root = f.chain(spec.root);
  r.spine = f.chain(spec.spine);
  r.neck = f.chain(spec.neck);
  r.head = f.role(spec.head);
  if (r.root.empty()) fail("skeleton (" + r.family + ")", "has no hips joint");
  if (r.spine.empty()) fail("skeleton (" + r.family + ")", "has no spine joint (" + f.prefix + expand(spec.spine[0], 0) + " ...)");
  for (int s = 0; s < 2; ++s) {
    SideRoles& side = r.side[s];
    side.shoulder = f.role(spec.shoulder, s);
    side.arm = f.role(spec.arm, s);
    side.arm_twist = f.role(spec.arm_twist, s);
    side.forearm = f.role(spec.forearm, s);
    side.forearm_twist = f.role(spec.forearm_twist, s);
    side.hand = f.role(spec.hand, s);
    for (int k = 0; k < 5; ++k) side.fingers[k] = f.chain(spec.fingers[k], s);
    side.leg = f.chain(spec.leg, s);
  }
  return r;
}

std::vector<int> family_joint_set(const Skeleton& sk, const std::string& set) {
  if (set != "upper-body" && set != "upper-body-fingers" && set != "full-body")
    fail("joint set '" + set + "'", "not a named set (upper-body, upper-body-fingers, full-body)");
  const SkeletonRoles r = skeleton_roles(sk);
  const std::string where = r.family + " skeleton";
  std::vector<int> out;
  auto add = [&](int j) { if (j >= 0) out.push_back(j); };
  if (set == "full-body") {
    out = r.root;
    for (const SideRoles& s : r.side) {
      if (s.leg.size() != 2) fail(where, "full-body needs an upper and a lower leg on each side");
      out.insert(out.end(), s.leg.begin(), s.leg.end());
    }
  }
  out.insert(out.end(), r.spine.begin(), r.spine.end());
  for (const SideRoles& s : r.side)
    for (int j : {s.shoulder, s.arm, s.arm_twist, s.forearm, s.forearm_twist, s.hand}) add(j);
  out.insert(out.end(), r.neck.begin(), r.neck.end());
  add(r.head);
  if (set == "upper-body-fingers")
    for (int s = 0; s < 2; ++s) {
      const size_t before = out.size();
      for (const auto& chain : r.side[s].fingers) out.insert(out.end(), chain.begin(), chain.end());
      if (out.size() == before)
        fail(where, std::string("has no finger joints on the ") + (s ? "right" : "left") +
                        " hand; use upper-body, or list the joints in a file and pass --joints FILE");
    }
  return out;
}

}  // namespace transgesture
