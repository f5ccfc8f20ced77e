// Retargeting by joint roles with rest-pose correction (synth_skeleton.hpp).
#include "data/synth_skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "motion/joint_sets.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/parallel.hpp"

namespace transgesture {
namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// Target joint k of a chain of n takes source joint round(k (m-1) / (n-1)); one target joint
// takes the last source joint (the chest of a spine, the hips of a root chain).
void map_chain(const std::vector<int>& t, const std::vector<int>& s, std::map<int, int>& out) {
  if (t.empty() || s.empty()) return;
  for (size_t k = 0; k < t.size(); ++k)
    out[t[k]] = t.size() == 1 ? s.back() : s[std::lround(double(k) * (s.size() - 1) / (t.size() - 1))];
}

std::map<int, int> role_pairs(const SkeletonRoles& t, const SkeletonRoles& s) {
  std::map<int, int> m;
  map_chain(t.root, s.root, m);
  map_chain(t.spine, s.spine, m);
  map_chain(t.neck, s.neck, m);
  m[t.head] = s.head;
  for (int k = 0; k < 2; ++k) {
    const SideRoles &a = t.side[k], &b = s.side[k];
    for (auto [x, y] : {std::pair{a.shoulder, b.shoulder}, {a.arm, b.arm}, {a.arm_twist, b.arm_twist},
                        {a.forearm, b.forearm}, {a.forearm_twist, b.forearm_twist}, {a.hand, b.hand}})
      if (x >= 0 && y >= 0) m[x] = y;
    for (int f = 0; f < 5; ++f) map_chain(a.fingers[f], b.fingers[f], m);
    map_chain(a.leg, b.leg, m);
  }
  return m;
}

// The joint each role joint points at in the rest pose: the next joint of its role chain,
// else its first child.
std::map<int, int> role_tips(const Skeleton& sk, const SkeletonRoles& r) {
  std::map<int, int> tip;
  auto chain = [&](std::vector<int> c) {
    for (size_t k = 0; k + 1 < c.size(); ++k) tip[c[k]] = c[k + 1];
  };
  std::vector<int> axial = r.spine;
  axial.insert(axial.end(), r.neck.begin(), r.neck.end());
  axial.push_back(r.head);
  chain(axial);
  for (const SideRoles& s : r.side) {
    std::vector<int> arm;
    for (int j : {s.shoulder, s.arm, s.arm_twist, s.forearm, s.forearm_twist, s.hand})
      if (j >= 0) arm.push_back(j);
    for (int f : {2, 1, 3, 4, 0})  // the hand points at its middle finger, else another
      if (!s.fingers[f].empty()) { arm.push_back(s.fingers[f][0]); break; }
    chain(arm);
    for (const auto& f : s.fingers) chain(f);
    chain(s.leg);
  }
  for (size_t j = 0; j < sk.joints.size(); ++j) {
    const int p = sk.joints[j].parent;
    if (p >= 0 && !tip.count(p)) tip[p] = static_cast<int>(j);
  }
  return tip;
}

// World positions with every rotation 0 and position channels at the offsets.
std::vector<Vector3d> rest_positions(const Skeleton& sk) {
  std::vector<double> frame(sk.NumChannels(), 0.0);
  for (const Joint& j : sk.joints)
    for (size_t c = 0; c < j.channels.size(); ++c)
      if (!is_rotation(j.channels[c])) frame[j.first_channel + c] = j.offset[static_cast<int>(j.channels[c]) % 3];
  ForwardKinematics fk(sk);
  fk.compute(frame.data());
  return fk.positions();
}

// Columns: left, up, forward of a skeleton at rest.
Matrix3d body_frame(const std::vector<Vector3d>& p, const SkeletonRoles& r, const char* which) {
  const Vector3d up = p[r.head] - p[r.hips()];
  const Vector3d left = p[r.side[0].arm] - p[r.side[1].arm];
  if (up.norm() < 1e-9 || left.norm() < 1e-9)
    fail(std::string("retarget: ") + which, "the rest pose has the head on the hips or both arms at one point");
  Matrix3d b;
  b.col(1) = up.normalized();
  b.col(0) = (left - left.dot(b.col(1)) * b.col(1)).normalized();
  b.col(2) = b.col(0).cross(b.col(1));
  return b;
}

// BVH files keep their axes aligned with the body (Y or Z up, facing an axis), so the
// alignment snaps to the nearest axis permutation; a body tilted in its rest pose (head ahead
// of the hips) then does not tilt the motion. Far from any permutation, it is kept as is.
Matrix3d snap_to_axes(const Matrix3d& a) {
  Matrix3d p = Matrix3d::Zero();
  for (int c = 0; c < 3; ++c) {
    Eigen::Index r;
    const double v = a.col(c).cwiseAbs().maxCoeff(&r);
    if (v < 0.9) return a;
    p(r, c) = a(r, c) > 0 ? 1 : -1;
  }
  return std::abs(p.determinant() - 1) < 1e-9 ? p : a;
}

// Rest-pose bone of joint j: towards its tip, past tips at the same point (GENEA's arm twist
// joint sits on the arm joint). Zero when there is none.
Vector3d bone(const std::map<int, int>& tips, const std::vector<Vector3d>& p, int j) {
  for (auto it = tips.find(j); it != tips.end(); it = tips.find(it->second))
    if ((p[it->second] - p[j]).norm() > 1e-6) return p[it->second] - p[j];
  return Vector3d::Zero();
}

double unwrap(double a, double ref) { return a - 360.0 * std::round((a - ref) / 360.0); }

}  // namespace

struct Retargeter::Impl {
  Skeleton src, tgt;
  double frame_time = 0;
  std::vector<int> source_of;     // per target joint: source joint or -1
  std::vector<Matrix3d> correct;  // per target joint: rest-pose correction C
  std::vector<ChannelLayout> layouts;
  Matrix3d align;                 // source world -> target world
  double scale = 1;
  int src_hips = 0;
  Vector3d src_hips_rest, tgt_root_base;
};

Retargeter::Retargeter(const Skeleton& source, const Motion& target) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.src = source;
  m.tgt = target.skeleton;
  m.frame_time = target.frame_time;
  const SkeletonRoles rs = skeleton_roles(source), rt = skeleton_roles(m.tgt);
  const std::vector<Vector3d> ps = rest_positions(source), pt = rest_positions(m.tgt);
  const Matrix3d bs = body_frame(ps, rs, "source"), bt = body_frame(pt, rt, "target");
  m.align = snap_to_axes(bt * bs.transpose());
  m.scale = (pt[rt.head] - pt[rt.hips()]).norm() / (ps[rs.head] - ps[rs.hips()]).norm();
  m.src_hips = rs.hips();
  m.src_hips_rest = ps[rs.hips()];
  const int n = static_cast<int>(m.tgt.joints.size());
  m.source_of.assign(n, -1);
  m.correct.assign(n, Matrix3d::Identity());
  for (const Joint& j : m.tgt.joints) m.layouts.push_back(channel_layout(j));
  const std::map<int, int> tips_s = role_tips(source, rs), tips_t = role_tips(m.tgt, rt);
  const std::vector<int>& root_chain = rt.root;
  for (auto [t, s] : role_pairs(rt, rs)) {
    if (m.layouts[t].num_rot != 3) continue;  // cannot hold a free rotation: left at rest
    m.source_of[t] = s;
    if (std::count(root_chain.begin(), root_chain.end(), t)) continue;  // the root chain sets the facing
    const Vector3d dt = bone(tips_t, pt, t), ds = m.align * bone(tips_s, ps, s);
    if (dt.norm() > 1e-9 && ds.norm() > 1e-9)
      m.correct[t] = Eigen::Quaterniond::FromTwoVectors(dt, ds).toRotationMatrix();
  }
  // Root placement: the target file's first frame, where it has position channels.
  const Joint& root = m.tgt.joints[0];
  m.tgt_root_base = Vector3d(root.offset[0], root.offset[1], root.offset[2]);
  for (int a = 0; a < 3; ++a)
    if (m.layouts[0].pos_col[a] >= 0) m.tgt_root_base[a] = target.Frame(0)[m.layouts[0].pos_col[a]];
}

Retargeter::~Retargeter() = default;

Motion Retargeter::apply(const Motion& in) const {
  const Impl& m = *impl_;
  if (in.skeleton.joints.size() != m.src.joints.size()) fail("retarget", "motion is not on the source skeleton");
  Motion out;
  out.skeleton = m.tgt;
  out.frame_time = m.frame_time;
  out.num_frames = in.num_frames;
  const int nc = m.tgt.NumChannels(), nj = static_cast<int>(m.tgt.joints.size());
  out.values.assign(static_cast<size_t>(in.num_frames) * nc, 0.0);
  ForwardKinematics fk(in.skeleton);
  std::vector<Matrix3d> world(nj);
  for (int f = 0; f < in.num_frames; ++f) {
    fk.compute(in.Frame(f));
    double* v = out.Frame(f);
    const double* prev = f ? out.Frame(f - 1) : nullptr;
    for (int j = 0; j < nj; ++j) {
      const Joint& joint = m.tgt.joints[j];
      const ChannelLayout& l = m.layouts[j];
      for (int a = 0; a < 3; ++a)
        if (l.pos_col[a] >= 0) v[l.pos_col[a]] = joint.offset[a];
      const Matrix3d parent = joint.parent < 0 ? Matrix3d::Identity() : world[joint.parent];
      world[j] = parent;
      if (joint.end_site || m.source_of[j] < 0) continue;
      const Matrix3d want = m.align * fk.rotations()[m.source_of[j]] * m.align.transpose() * m.correct[j];
      const Vector3d e = matrix_to_euler(parent.transpose() * want, l.order);
      for (int i = 0; i < 3; ++i) v[l.rot_col[i]] = prev ? unwrap(e[i], prev[l.rot_col[i]]) : e[i];
      world[j] = parent * local_rotation(l, v);
    }
    const Vector3d root = m.tgt_root_base + m.scale * m.align * (fk.positions()[m.src_hips] - m.src_hips_rest);
    for (int a = 0; a < 3; ++a)
      if (m.layouts[0].pos_col[a] >= 0) v[m.layouts[0].pos_col[a]] = root[a];
  }
  return out;
}

void retarget_corpus(const fs::path& dir, const Motion& target, int threads) {
  std::vector<fs::path> files;
  for (const char* split : {"trn", "val"}) {
    std::error_code ec;
    if (!fs::is_directory(dir / split / "bvh", ec)) continue;
    for (const auto& e : fs::directory_iterator(dir / split / "bvh"))
      if (e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) return;
  const Retargeter r(read_bvh(files[0]).skeleton, target);
  parallel_for(files.size(), threads, [&](size_t i) { write_bvh(files[i], r.apply(read_bvh(files[i]))); });
}

}  // namespace transgesture
