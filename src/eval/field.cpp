#include "eval/field.hpp"

#include <cstdio>

#include "transgesture/error.hpp"

namespace transgesture {

namespace {

FrameMatrix roll(const FrameMatrix& x, Eigen::Index shift) {
  const Eigen::Index n = x.rows();
  FrameMatrix y(n, x.cols());
  for (Eigen::Index t = 0; t < n; ++t) y.row(t) = x.row((t + shift) % n);
  return y;
}

FrameMatrix fit_length(const FrameMatrix& x, Eigen::Index n) {
  FrameMatrix y(n, x.cols());
  for (Eigen::Index t = 0; t < n; ++t) y.row(t) = x.row(t % x.rows());
  return y;
}

}  // namespace

std::vector<MotionSet> baseline_sets(const std::vector<FrameMatrix>& gt, double fps, double shift_seconds) {
  if (gt.empty()) fail("baselines", "no ground-truth clips");
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(gt[0].cols());
  double frames = 0;
  for (const FrameMatrix& c : gt) mean += c.colwise().sum(), frames += static_cast<double>(c.rows());
  mean /= frames;
  MotionSet mp{"mean pose", {}}, shifted{"gt shifted " + std::to_string(static_cast<int>(std::lround(shift_seconds))) + " s", {}},
      mismatched{"mismatched gt", {}};
  const Eigen::Index shift = static_cast<Eigen::Index>(std::lround(shift_seconds * fps));
  for (size_t i = 0; i < gt.size(); ++i) {
    const FrameMatrix& c = gt[i];
    mp.clips.push_back(mean.replicate(c.rows(), 1));
    shifted.clips.push_back(roll(c, c.rows() > 0 ? shift % c.rows() : 0));
    mismatched.clips.push_back(gt.size() > 1 ? fit_length(gt[(i + 1) % gt.size()], c.rows()) : roll(c, c.rows() / 2));
  }
  return {mp, shifted, mismatched};
}

FieldRow field_row(const MotionSet& set, const std::vector<FrameMatrix>& gt,
                   const std::vector<std::vector<double>>& audio_beats, double fps, const BeatConfig& beat,
                   bool with_cca) {
  if (set.clips.size() != gt.size()) fail("field measures", set.name + ": clip count differs from the ground truth");
  FieldRow r;
  r.name = set.name;
  double div = 0, frames = 0, bsum = 0;
  int bclips = 0;
  Eigen::Index total = 0;
  for (const FrameMatrix& c : set.clips) total += c.rows();
  FrameMatrix px(total, gt[0].cols()), gx(total, gt[0].cols());
  Eigen::Index at = 0;
  const std::vector<double> ref = mean_joint_speeds(gt, fps);  // BEAT's threshold reference
  for (size_t i = 0; i < gt.size(); ++i) {
    const FrameMatrix& c = set.clips[i];
    if (c.rows() != gt[i].rows() || c.cols() != gt[i].cols()) fail("field measures", set.name + ": clip shape differs");
    div += l1_diversity(c) * static_cast<double>(c.rows());
    frames += static_cast<double>(c.rows());
    if (i < audio_beats.size() && !audio_beats[i].empty()) {
      bsum += beat_consistency(c, fps, audio_beats[i], beat, &ref);
      ++bclips;
    }
    px.middleRows(at, c.rows()) = c;
    gx.middleRows(at, c.rows()) = gt[i];
    at += c.rows();
  }
  r.l1div = div / frames;
  if (bclips) r.beat = bsum / bclips;
  if (with_cca) r.cca = canonical_correlation(px, gx);
  return r;
}

nlohmann::json FieldRow::to_json() const {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return {{"name", name}, {"fgd", num(fgd)}, {"fgd_raw", num(fgd_raw)}, {"beat_consistency", num(beat)},
          {"l1div", num(l1div)}, {"cca", num(cca)}};
}

std::string field_table(const std::vector<FieldRow>& rows, const std::string& note) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-24s | %9s %11s | %9s | %9s | %6s\n", "motion", "FGD", "FGD raw", "beat cons",
                "L1div cm", "CCA");
  out += line;
  auto cell = [](double v, const char* fmt, int width) {
    char b[32];
    if (std::isfinite(v)) std::snprintf(b, sizeof b, fmt, width, v);
    else std::snprintf(b, sizeof b, "%*s", width, "-");
    return std::string(b);
  };
  for (const FieldRow& r : rows) {
    std::snprintf(line, sizeof line, "%-24.24s | %s %s | %s | %s | %s\n", r.name.c_str(), cell(r.fgd, "%*.3f", 9).c_str(),
                  cell(r.fgd_raw, "%*.1f", 11).c_str(), cell(r.beat, "%*.4f", 9).c_str(),
                  cell(r.l1div, "%*.2f", 9).c_str(), cell(r.cca, "%*.3f", 6).c_str());
    out += line;
  }
  out += "FGD: lower = closer to the ground truth's distribution; beat consistency: higher = motion beats nearer audio onsets\n";
  if (!note.empty()) out += note + "\n";
  return out;
}

}  // namespace transgesture
