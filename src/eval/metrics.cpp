#include "eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "motion/motion_features.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

namespace fs = std::filesystem;

void EvalConfig::Validate() const {
  if (joints.empty()) fail("EvalConfig.joints", "empty joint set");
  if (!(bin_width > 0) || !std::isfinite(bin_width)) fail("EvalConfig.bin_width", "must be a positive number");
  if (!(fps > 0) || !std::isfinite(fps) || fps > 10000) fail("EvalConfig.fps", "must be in (0, 10000]");
  if (!(active_speed > 0) || !std::isfinite(active_speed)) fail("EvalConfig.active_speed", "must be a positive number");
}

ExpmapStats expmap_stats(const FrameMatrix& e) {
  ExpmapStats s;
  if (e.rows() == 0 || e.cols() == 0) return s;
  s.mean = e.mean();
  double std_sum = 0;
  for (Eigen::Index d = 0; d < e.cols(); ++d) {
    const double m = e.col(d).mean();
    std_sum += std::sqrt((e.col(d).array() - m).square().mean());
  }
  s.std = std_sum / static_cast<double>(e.cols());
  return s;
}

namespace {

// Sum and count of per-joint |Δ^order p| (order 1..3), unscaled.
void diff_norms(const FrameMatrix& p, int order, double& sum, size_t& count) {
  static const double kCoef[4][4] = {{0}, {-1, 1}, {1, -2, 1}, {-1, 3, -3, 1}};
  const Eigen::Index joints = p.cols() / 3;
  for (Eigen::Index t = 0; t + order < p.rows(); ++t)
    for (Eigen::Index j = 0; j < joints; ++j) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      for (int k = 0; k <= order; ++k) d += kCoef[order][k] * p.block<1, 3>(t + k, 3 * j).transpose();
      sum += d.norm();
      ++count;
    }
}

double average_diff(const FrameMatrix& p, int order, double fps) {
  double sum = 0;
  size_t count = 0;
  diff_norms(p, order, sum, count);
  return count ? sum / static_cast<double>(count) * std::pow(fps, order) : 0.0;
}

}  // namespace

double average_acceleration(const FrameMatrix& positions, double fps) { return average_diff(positions, 2, fps); }
double average_jerk(const FrameMatrix& positions, double fps) { return average_diff(positions, 3, fps); }

std::vector<double> joint_speeds(const FrameMatrix& p, double fps) {
  std::vector<double> v;
  const Eigen::Index joints = p.cols() / 3;
  if (p.rows() < 2) return v;
  v.reserve(static_cast<size_t>((p.rows() - 1) * joints));
  for (Eigen::Index t = 0; t + 1 < p.rows(); ++t)
    for (Eigen::Index j = 0; j < joints; ++j)
      v.push_back((p.block<1, 3>(t + 1, 3 * j) - p.block<1, 3>(t, 3 * j)).norm() * fps);
  return v;
}

double hellinger_distance(const std::vector<double>& a, const std::vector<double>& b, double bin_width) {
  if (a.empty() || b.empty()) fail("hellinger_distance", "empty sample");
  if (!(bin_width > 0)) fail("hellinger_distance", "bin width must be positive");
  double top = 0;
  for (const auto* s : {&a, &b})
    for (double x : *s) {
      if (!std::isfinite(x) || x < 0) fail("hellinger_distance", "values must be finite and >= 0");
      top = std::max(top, x);
    }
  const double nb = std::floor(top / bin_width) + 1;  // the maximum gets a bin of its own
  if (nb > 5e7) fail("hellinger_distance", "more than 50 million bins (max speed " + std::to_string(top) +
                                               "); use a larger bin width");
  const size_t bins = static_cast<size_t>(nb);
  std::vector<double> ha(bins, 0.0), hb(bins, 0.0);
  auto fill = [&](const std::vector<double>& s, std::vector<double>& h) {
    for (double x : s) h[std::min(bins - 1, static_cast<size_t>(x / bin_width))] += 1.0;
  };
  fill(a, ha);
  fill(b, hb);
  double bc = 0;
  for (size_t i = 0; i < bins; ++i) bc += std::sqrt(ha[i] * hb[i]);
  bc /= std::sqrt(static_cast<double>(a.size()) * static_cast<double>(b.size()));
  return std::sqrt(std::max(0.0, 1.0 - bc));
}

namespace {

// Pooled per-dimension mean and sum of squared deviations (Chan et al. merge).
struct DimPool {
  std::vector<double> mean, m2;
  double n = 0;
  void add(const FrameMatrix& e) {
    if (mean.empty()) mean.assign(e.cols(), 0.0), m2.assign(e.cols(), 0.0);
    const double nb = static_cast<double>(e.rows());
    for (Eigen::Index d = 0; d < e.cols(); ++d) {
      const double mb = e.col(d).mean();
      const double m2b = (e.col(d).array() - mb).square().sum();
      const double delta = mb - mean[d];
      mean[d] += delta * nb / (n + nb);
      m2[d] += m2b + delta * delta * n * nb / (n + nb);
    }
    n += nb;
  }
  ExpmapStats stats() const {
    ExpmapStats s;
    if (mean.empty() || n == 0) return s;
    for (size_t d = 0; d < mean.size(); ++d) s.mean += mean[d], s.std += std::sqrt(m2[d] / n);
    s.mean /= static_cast<double>(mean.size());
    s.std /= static_cast<double>(mean.size());
    return s;
  }
};

struct Pool {
  DimPool pred_e, gt_e;
  double jerk[2] = {0, 0}, accel[2] = {0, 0};
  size_t jerk_n = 0, accel_n = 0;
  std::vector<double> speeds[2];
  int frames = 0;
  SymmetryPool symmetry;
};

std::vector<int> position_joints(const Skeleton& s, const std::vector<int>& joint_set, const EvalConfig& c) {
  if (c.positions_on_joint_set) return joint_set;
  std::vector<int> idx;
  for (size_t i = 0; i < s.joints.size(); ++i)
    if (!s.joints[i].end_site) idx.push_back(static_cast<int>(i));
  return idx;
}

FrameMatrix select_positions(const Motion& m, const std::vector<int>& joints) {
  const FrameMatrix all = joint_positions(m);
  FrameMatrix p(all.rows(), 3 * static_cast<Eigen::Index>(joints.size()));
  for (size_t j = 0; j < joints.size(); ++j) p.middleCols(3 * j, 3) = all.middleCols(3 * joints[j], 3);
  return p;
}

Motion prepare(const Motion& m, const EvalConfig& c) {
  if (m.num_frames < 1) fail("evaluate", "motion has no frames");
  return std::abs(m.FrameRate() - c.fps) > 1e-6 * c.fps ? resample_motion(m, c.fps) : m;
}

ExpmapStats expmap_part(const FrameMatrix& e, DimPool& pool) {
  pool.add(e);
  return expmap_stats(e);
}

void finish_diffs(EvalMetrics& r) {
  r.mean_abs_diff = std::abs(r.pred.mean - r.gt.mean);
  r.std_abs_diff = std::abs(r.pred.std - r.gt.std);
  r.std_ratio = r.gt.std > 0 ? r.pred.std / r.gt.std : (r.pred.std > 0 ? INFINITY : 1.0);
}

EvalMetrics evaluate_pair(const std::string& name, const Motion& pred0, const Motion& gt0, const EvalConfig& c,
                          Pool& pool, std::vector<std::string>& warnings) {
  Motion pred = prepare(pred0, c), gt = prepare(gt0, c);
  const int frames = std::min(pred.num_frames, gt.num_frames);
  if (pred.num_frames != gt.num_frames)
    warnings.push_back(name + ": frame counts differ at " + std::to_string(c.fps) + " fps (pred " +
                       std::to_string(pred.num_frames) + ", gt " + std::to_string(gt.num_frames) +
                       "); using the first " + std::to_string(frames));
  if (frames < 4) fail(name, "only " + std::to_string(frames) + " aligned frames; need at least 4 (jerk)");
  for (Motion* m : {&pred, &gt}) {
    m->values.resize(static_cast<size_t>(frames) * m->skeleton.NumChannels());
    m->num_frames = frames;
  }
  const std::vector<int> js_p = resolve_joint_set(pred.skeleton, c.joints);
  const std::vector<int> js_g = resolve_joint_set(gt.skeleton, c.joints);
  const std::vector<int> pj_p = position_joints(pred.skeleton, js_p, c), pj_g = position_joints(gt.skeleton, js_g, c);
  if (pj_p.size() != pj_g.size()) fail(name, "pred and gt skeletons have different joints");
  for (size_t i = 0; i < pj_p.size(); ++i)
    if (pred.skeleton.joints[pj_p[i]].name != gt.skeleton.joints[pj_g[i]].name)
      fail(name, "pred joint '" + pred.skeleton.joints[pj_p[i]].name + "' vs gt joint '" +
                     gt.skeleton.joints[pj_g[i]].name + "': skeletons differ");
  EvalMetrics r;
  r.name = name;
  r.frames = frames;
  r.pred = expmap_part(motion_expmaps(pred, js_p), pool.pred_e);
  r.gt = expmap_part(motion_expmaps(gt, js_g), pool.gt_e);
  finish_diffs(r);
  const FrameMatrix pp = select_positions(pred, pj_p), pg = select_positions(gt, pj_g);
  const FrameMatrix* ps[2] = {&pp, &pg};
  double* jerk_out[2] = {&r.pred_jerk, &r.gt_jerk};
  double* acc_out[2] = {&r.pred_accel, &r.gt_accel};
  for (int k = 0; k < 2; ++k) {
    double js = 0, as = 0;
    size_t jn = 0, an = 0;
    diff_norms(*ps[k], 3, js, jn);
    diff_norms(*ps[k], 2, as, an);
    *jerk_out[k] = js / jn * std::pow(c.fps, 3);
    *acc_out[k] = as / an * std::pow(c.fps, 2);
    pool.jerk[k] += js;
    pool.accel[k] += as;
    if (k == 0) pool.jerk_n += jn, pool.accel_n += an;
  }
  std::vector<double> sp = joint_speeds(pp, c.fps), sg = joint_speeds(pg, c.fps);
  r.hellinger_speed = hellinger_distance(sp, sg, c.bin_width);
  pool.speeds[0].insert(pool.speeds[0].end(), sp.begin(), sp.end());
  pool.speeds[1].insert(pool.speeds[1].end(), sg.begin(), sg.end());
  r.symmetry = symmetry_metrics(pred, gt, c.speech ? c.speech(name, frames) : std::vector<uint8_t>(), c.active_speed);
  pool.symmetry.add(r.symmetry, frames);
  pool.frames += frames;
  return r;
}

std::map<std::string, fs::path> list_bvh(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) fail(p.string(), "no such file or folder");
  std::map<std::string, fs::path> out;
  if (!fs::is_directory(p, ec)) {
    out[p.stem().string()] = p;
    return out;
  }
  for (const fs::directory_entry& e : fs::directory_iterator(p)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (e.is_regular_file() && ext == ".bvh") out[e.path().stem().string()] = e.path();
  }
  return out;
}

}  // namespace

EvalReport evaluate_motions(const std::vector<std::string>& names, const std::vector<Motion>& preds,
                            const std::vector<Motion>& gts, const EvalConfig& config) {
  config.Validate();
  if (names.size() != preds.size() || names.size() != gts.size()) fail("evaluate", "names, preds and gts differ in size");
  if (names.empty()) fail("evaluate", "no pairs to evaluate");
  EvalReport rep;
  Pool pool;
  for (size_t i = 0; i < names.size(); ++i)
    rep.clips.push_back(evaluate_pair(names[i], preds[i], gts[i], config, pool, rep.warnings));
  EvalMetrics& o = rep.overall;
  o.name = "overall";
  o.frames = pool.frames;
  o.pred = pool.pred_e.stats();
  o.gt = pool.gt_e.stats();
  finish_diffs(o);
  o.pred_jerk = pool.jerk[0] / pool.jerk_n * std::pow(config.fps, 3);
  o.gt_jerk = pool.jerk[1] / pool.jerk_n * std::pow(config.fps, 3);
  o.pred_accel = pool.accel[0] / pool.accel_n * std::pow(config.fps, 2);
  o.gt_accel = pool.accel[1] / pool.accel_n * std::pow(config.fps, 2);
  o.hellinger_speed = hellinger_distance(pool.speeds[0], pool.speeds[1], config.bin_width);
  o.symmetry = pool.symmetry.overall();
  return rep;
}

EvalReport evaluate_paths(const fs::path& pred, const fs::path& gt, const EvalConfig& config) {
  config.Validate();
  const auto P = list_bvh(pred), G = list_bvh(gt);
  std::error_code ec;
  const bool both_files = !fs::is_directory(pred, ec) && !fs::is_directory(gt, ec);
  std::vector<std::string> names, up, ug;
  std::vector<Motion> ps, gs;
  auto add = [&](const std::string& name, const fs::path& a, const fs::path& b) {
    names.push_back(name);
    ps.push_back(read_bvh(a));
    gs.push_back(read_bvh(b));
  };
  if (both_files) {
    add(P.begin()->first, P.begin()->second, G.begin()->second);
  } else {
    for (const auto& [stem, path] : P) {
      auto it = G.find(stem);
      if (it == G.end()) up.push_back(stem);
      else add(stem, path, it->second);
    }
    for (const auto& [stem, path] : G)
      if (!P.count(stem)) ug.push_back(stem);
    if (names.empty())
      fail(pred.string() + " vs " + gt.string(), "no BVH file stems match (" + std::to_string(P.size()) +
                                                     " pred, " + std::to_string(G.size()) + " gt files)");
  }
  EvalReport rep = evaluate_motions(names, ps, gs, config);
  rep.unmatched_pred = up;
  rep.unmatched_gt = ug;
  for (const std::string& s : up) rep.warnings.push_back("pred '" + s + "' has no ground truth; skipped");
  for (const std::string& s : ug) rep.warnings.push_back("gt '" + s + "' has no prediction; skipped");
  return rep;
}

nlohmann::json EvalMetrics::to_json() const {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return {{"name", name},
          {"frames", frames},
          {"expmap", {{"pred_mean", num(pred.mean)}, {"gt_mean", num(gt.mean)}, {"mean_abs_diff", num(mean_abs_diff)},
                      {"pred_std", num(pred.std)}, {"gt_std", num(gt.std)}, {"std_abs_diff", num(std_abs_diff)},
                      {"std_ratio", num(std_ratio)}}},
          {"positions", {{"pred_jerk", num(pred_jerk)}, {"gt_jerk", num(gt_jerk)}, {"pred_accel", num(pred_accel)},
                         {"gt_accel", num(gt_accel)}, {"hellinger_speed", num(hellinger_speed)}}},
          {"symmetry", symmetry.to_json()}};
}

nlohmann::json EvalReport::to_json() const {
  nlohmann::json j;
  j["overall"] = overall.to_json();
  j["clips"] = nlohmann::json::array();
  for (const EvalMetrics& m : clips) j["clips"].push_back(m.to_json());
  j["unmatched_pred"] = unmatched_pred;
  j["unmatched_gt"] = unmatched_gt;
  j["warnings"] = warnings;
  return j;
}

std::string EvalReport::table() const {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-24s %7s | %-26s | %-26s %6s | %-19s | %-19s | %9s\n", "clip", "frames",
                "expmap mean pred/gt/|d|", "expmap std pred/gt/|d|", "ratio", "jerk pred/gt", "accel pred/gt",
                "hellinger");
  out += line;
  auto row = [&](const EvalMetrics& m) {
    std::snprintf(line, sizeof line, "%-24.24s %7d | %8.4f %8.4f %8.4f | %8.4f %8.4f %8.4f %6.3f | %9.1f %9.1f | %9.1f %9.1f | %9.4f\n",
                  m.name.c_str(), m.frames, m.pred.mean, m.gt.mean, m.mean_abs_diff, m.pred.std, m.gt.std,
                  m.std_abs_diff, m.std_ratio, m.pred_jerk, m.gt_jerk, m.pred_accel, m.gt_accel, m.hellinger_speed);
    out += line;
  };
  for (const EvalMetrics& m : clips) row(m);
  if (clips.size() > 1) row(overall);
  out += "expmap: radians (joint set); jerk cm/s^3, accel cm/s^2, hellinger of joint speeds (0 = same)\n";
  out += symmetry_table(*this);
  return out;
}

}  // namespace transgesture
