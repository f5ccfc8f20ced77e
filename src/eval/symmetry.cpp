// Arm symmetry and activity measures (see symmetry.hpp, docs/evaluation.md).
#include "eval/symmetry.hpp"

#include <cstdio>
#include "eval/metrics.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "transgesture/error.hpp"

namespace transgesture {

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) fail("pearson", "series differ in length");
  const size_t n = a.size();
  if (n < 2) return NAN;
  double ma = 0, mb = 0;
  for (size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
  ma /= double(n), mb /= double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  // A series constant to rounding has no correlation.
  const double eps = 1e-20 * double(n) * (1 + ma * ma + mb * mb);
  if (saa <= eps || sbb <= eps) return NAN;
  return sab / std::sqrt(saa * sbb);
}

int find_wrist(const Skeleton& s, bool left) {
  const std::vector<std::string> exact = left ? std::vector<std::string>{"b_l_wrist", "lefthand", "leftwrist", "l_wrist", "left_wrist"}
                                              : std::vector<std::string>{"b_r_wrist", "righthand", "rightwrist", "r_wrist", "right_wrist"};
  auto lower = [](std::string x) {
    for (char& c : x) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return x;
  };
  for (const std::string& e : exact)
    for (size_t i = 0; i < s.joints.size(); ++i) {
      const std::string n = lower(s.joints[i].name);
      // "mixamorig:LeftHand" ends with the name after its namespace prefix
      if (!s.joints[i].end_site && (n == e || (n.size() > e.size() && n.compare(n.size() - e.size(), e.size(), e) == 0 && n[n.size() - e.size() - 1] == ':')))
        return static_cast<int>(i);
    }
  return -1;
}

void wrist_tracks(const FrameMatrix& p, int joint, double fps, std::vector<double>& speed, std::vector<double>& height) {
  const Eigen::Index n = p.rows();
  speed.assign(size_t(n), 0.0);
  height.assign(size_t(n), 0.0);
  for (Eigen::Index t = 0; t < n; ++t) {
    height[size_t(t)] = p(t, 3 * joint + 1);
    if (t > 0) speed[size_t(t)] = (p.block<1, 3>(t, 3 * joint) - p.block<1, 3>(t - 1, 3 * joint)).norm() * fps;
  }
  if (n > 1) speed[0] = speed[1];
}

ArmMeasures arm_measures(const Motion& m, const std::vector<uint8_t>& speech, double active_speed) {
  ArmMeasures r;
  const int l = find_wrist(m.skeleton, true), rw = find_wrist(m.skeleton, false);
  if (l < 0 || rw < 0 || m.num_frames < 2) return r;
  if (!speech.empty() && speech.size() != size_t(m.num_frames)) fail("arm_measures", "speech activity and motion differ in length");
  const FrameMatrix p = joint_positions(m);
  std::vector<double> sl, hl, sr, hr;
  wrist_tracks(p, l, m.FrameRate(), sl, hl);
  wrist_tracks(p, rw, m.FrameRate(), sr, hr);
  r.speed_corr = pearson(sl, sr);
  r.height_corr = pearson(hl, hr);
  double on[3] = {0, 0, 0}, all[3] = {0, 0, 0};  // all frames, speech, silence
  for (size_t t = 0; t < sl.size(); ++t) {
    const bool active = std::max(sl[t], sr[t]) > active_speed;
    const int k = speech.empty() ? -1 : (speech[t] ? 1 : 2);
    on[0] += active, all[0] += 1;
    if (k > 0) on[k] += active, all[k] += 1;
  }
  double* out[3] = {&r.active, &r.active_speech, &r.active_silence};
  for (int k = 0; k < 3; ++k) *out[k] = all[k] > 0 ? on[k] / all[k] : NAN;
  return r;
}

SymmetryMetrics symmetry_metrics(const Motion& pred, const Motion& gt, const std::vector<uint8_t>& speech,
                                 double active_speed) {
  if (!(active_speed > 0) || !std::isfinite(active_speed)) fail("symmetry_metrics", "active speed must be a positive number");
  SymmetryMetrics s;
  s.pred = arm_measures(pred, speech, active_speed);
  s.gt = arm_measures(gt, speech, active_speed);
  for (uint8_t x : speech) (x ? s.speech_frames : s.silence_frames)++;
  return s;
}

void SymmetryPool::add(const SymmetryMetrics& m, int n) {
  const ArmMeasures* a[2] = {&m.pred, &m.gt};
  for (int k = 0; k < 2; ++k) {
    const double c[2] = {a[k]->speed_corr, a[k]->height_corr};
    for (int i = 0; i < 2; ++i)
      if (std::isfinite(c[i])) sums[k][i] += n * c[i], wc[k][i] += n;
    if (std::isfinite(a[k]->active)) act[k][0] += a[k]->active * n;
    if (std::isfinite(a[k]->active_speech)) act[k][1] += a[k]->active_speech * m.speech_frames;
    if (std::isfinite(a[k]->active_silence)) act[k][2] += a[k]->active_silence * m.silence_frames;
  }
  frames += n, speech += m.speech_frames, silence += m.silence_frames;
}

SymmetryMetrics SymmetryPool::overall() const {
  SymmetryMetrics s;
  ArmMeasures* a[2] = {&s.pred, &s.gt};
  for (int k = 0; k < 2; ++k) {
    a[k]->speed_corr = wc[k][0] > 0 ? sums[k][0] / wc[k][0] : NAN;
    a[k]->height_corr = wc[k][1] > 0 ? sums[k][1] / wc[k][1] : NAN;
    a[k]->active = frames > 0 ? act[k][0] / frames : NAN;
    a[k]->active_speech = speech > 0 ? act[k][1] / speech : NAN;
    a[k]->active_silence = silence > 0 ? act[k][2] / silence : NAN;
  }
  s.speech_frames = int(speech), s.silence_frames = int(silence);
  return s;
}

nlohmann::json SymmetryMetrics::to_json() const {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  auto arm = [&](const ArmMeasures& a) {
    return nlohmann::json{{"speed_corr", num(a.speed_corr)}, {"height_corr", num(a.height_corr)}, {"active", num(a.active)},
                          {"active_speech", num(a.active_speech)}, {"active_silence", num(a.active_silence)}};
  };
  return {{"pred", arm(pred)}, {"gt", arm(gt)}, {"speech_frames", speech_frames}, {"silence_frames", silence_frames}};
}

std::string symmetry_table(const EvalReport& rep) {
  std::string out;
  char line[320];
  std::snprintf(line, sizeof line, "%-24s | %-15s | %-15s | %-15s | %-15s | %-15s\n", "arms (pred / gt)", "L-R speed corr",
                "L-R height corr", "active", "active: speech", "active: silence");
  out += line;
  auto row = [&](const std::string& name, const SymmetryMetrics& s) {
    const ArmMeasures &p = s.pred, &g = s.gt;
    std::snprintf(line, sizeof line, "%-24.24s | %6.3f / %6.3f | %6.3f / %6.3f | %6.3f / %6.3f | %6.3f / %6.3f | %6.3f / %6.3f\n",
                  name.c_str(), p.speed_corr, g.speed_corr, p.height_corr, g.height_corr, p.active, g.active, p.active_speech,
                  g.active_speech, p.active_silence, g.active_silence);
    out += line;
  };
  for (const EvalMetrics& m : rep.clips) row(m.name, m.symmetry);
  if (rep.clips.size() > 1) row(rep.overall.name, rep.overall.symmetry);
  out += "arms: correlation of left and right wrist speed and height over time; active = fraction of frames with a wrist\n"
         "faster than the --active-speed threshold, among all, speech and silent frames (nan: no --speech given)\n";
  return out;
}

}  // namespace transgesture
