#include "fgd/field_report.hpp"

#include <algorithm>
#include <map>

#include "audio/onsets.hpp"
#include "fgd/extractor.hpp"
#include "transgesture/error.hpp"

namespace transgesture::fgd {

namespace fs = std::filesystem;

std::vector<double> audio_beat_times(const fs::path& wav) {
  const MfccConfig mfcc;
  std::vector<double> t;
  for (int64_t f : detect_onsets(read_audio(wav), mfcc)) t.push_back(static_cast<double>(f) / mfcc.fps);
  return t;
}

namespace {

// Positions of every clip on `joints` at fps, each pair cut to the shorter.
void aligned_positions(const std::vector<Motion>& preds, const std::vector<Motion>& gts,
                       const std::vector<std::string>& joints, double fps, std::vector<FrameMatrix>& p,
                       std::vector<FrameMatrix>& g) {
  for (size_t i = 0; i < preds.size(); ++i) {
    FrameMatrix a = motion_positions(preds[i], joints, fps), b = motion_positions(gts[i], joints, fps);
    const Eigen::Index n = std::min(a.rows(), b.rows());
    p.push_back(a.topRows(n));
    g.push_back(b.topRows(n));
  }
}

// Ground truth against itself: first half of the clips against the rest (one clip: its halves).
void gt_halves(const std::vector<FrameMatrix>& gt, std::vector<FrameMatrix>& a, std::vector<FrameMatrix>& b) {
  if (gt.size() >= 2) {
    const size_t h = (gt.size() + 1) / 2;
    a.assign(gt.begin(), gt.begin() + h);
    b.assign(gt.begin() + h, gt.end());
  } else {
    const Eigen::Index h = gt[0].rows() / 2;
    a = {gt[0].topRows(h)};
    b = {gt[0].bottomRows(gt[0].rows() - h)};
  }
}

}  // namespace

FieldReport field_report(const std::vector<std::string>& names, const std::vector<Motion>& preds,
                         const std::vector<Motion>& gts, const std::vector<std::vector<double>>& beats,
                         const FieldOptions& o) {
  o.beat.Validate();
  if (names.empty() || preds.size() != names.size() || gts.size() != names.size())
    fail("field measures", "no pairs, or names, preds and gts differ in size");
  FieldReport rep;
  std::vector<std::string> joints;
  for (int i : resolve_joint_set(gts[0].skeleton, o.joints)) joints.push_back(gts[0].skeleton.joints[i].name);
  std::vector<FrameMatrix> pp, gp;
  aligned_positions(preds, gts, joints, o.fps, pp, gp);
  std::vector<MotionSet> sets = {{"gt (other half)", gp}, {"model", pp}};
  if (o.baselines)
    for (MotionSet& s : baseline_sets(gp, o.fps, o.shift_seconds)) sets.push_back(std::move(s));
  for (const MotionSet& s : sets) rep.rows.push_back(field_row(s, gp, beats, o.fps, o.beat, s.name != "gt (other half)"));
  if (o.extractor.empty()) return rep;
  const FgdExtractor e = load_extractor(o.extractor);
  rep.extractor_line = e.describe();
  rep.extractor = {{"checksum", e.checksum}, {"window", e.window}, {"fps", e.fps}, {"joints", e.joints},
                   {"training", e.training}, {"file", o.extractor.filename().string()}};
  std::vector<FrameMatrix> fp, fg;
  aligned_positions(preds, gts, e.joints, e.fps, fp, fg);
  std::vector<FrameMatrix> h1, h2;
  gt_halves(fg, h1, h2);
  std::vector<std::vector<FrameMatrix>> fsets = {h2, fp};
  if (o.baselines)
    for (MotionSet& s : baseline_sets(fg, e.fps, o.shift_seconds)) fsets.push_back(std::move(s.clips));
  for (size_t i = 0; i < fsets.size(); ++i) {
    const FgdResult r = fgd_between(e, i == 0 ? h1 : fg, fsets[i]);
    rep.rows[i].fgd = r.feature;
    rep.rows[i].fgd_raw = r.raw;
  }
  return rep;
}

namespace {

std::map<std::string, fs::path> bvh_by_stem(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) fail(p.string(), "no such file or folder");
  std::map<std::string, fs::path> out;
  if (!fs::is_directory(p, ec)) return {{p.stem().string(), p}};
  for (const fs::directory_entry& d : fs::directory_iterator(p)) {
    std::string ext = d.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (d.is_regular_file() && ext == ".bvh") out[d.path().stem().string()] = d.path();
  }
  return out;
}

}  // namespace

FieldReport field_report_paths(const fs::path& pred, const fs::path& gt, const FieldOptions& o) {
  std::error_code ec;
  const auto P = bvh_by_stem(pred), G = bvh_by_stem(gt);
  std::vector<std::string> names;
  std::vector<Motion> ps, gs;
  std::vector<std::pair<fs::path, fs::path>> pairs;
  if (!fs::is_directory(pred, ec) && !fs::is_directory(gt, ec)) {
    names.push_back(G.begin()->first);
    pairs.push_back({P.begin()->second, G.begin()->second});
  } else {
    for (const auto& [stem, path] : P)
      if (G.count(stem)) names.push_back(stem), pairs.push_back({path, G.at(stem)});
  }
  if (names.empty()) fail(pred.string() + " vs " + gt.string(), "no BVH file stems match");
  fs::path audio = o.audio;
  const fs::path gt_dir = fs::is_directory(gt, ec) ? gt : gt.parent_path();
  if (audio.empty() && fs::is_directory(gt_dir.parent_path() / "wav", ec)) audio = gt_dir.parent_path() / "wav";
  if (!audio.empty() && !fs::is_directory(audio, ec)) fail(audio.string(), "audio folder does not exist");
  std::vector<std::vector<double>> beats;
  std::vector<std::string> warnings;
  for (size_t i = 0; i < names.size(); ++i) {
    ps.push_back(read_bvh(pairs[i].first));
    gs.push_back(read_bvh(pairs[i].second));
    beats.emplace_back();
    if (audio.empty()) continue;
    const fs::path wav = audio / (names[i] + ".wav");
    if (!fs::exists(wav, ec)) {
      warnings.push_back(names[i] + ": no " + wav.string() + "; beat consistency without it");
      continue;
    }
    beats.back() = audio_beat_times(wav);
    if (beats.back().empty()) warnings.push_back(names[i] + ": no onsets in its audio; beat consistency without it");
  }
  if (audio.empty()) warnings.push_back("no audio folder (--audio, or GT/../wav): no beat consistency");
  FieldReport rep = field_report(names, ps, gs, beats, o);
  rep.warnings.insert(rep.warnings.begin(), warnings.begin(), warnings.end());
  return rep;
}

nlohmann::json FieldReport::to_json() const {
  nlohmann::json j;
  j["rows"] = nlohmann::json::array();
  for (const FieldRow& r : rows) j["rows"].push_back(r.to_json());
  j["extractor"] = extractor;
  j["warnings"] = warnings;
  return j;
}

std::string FieldReport::table() const {
  return field_table(rows, extractor_line.empty() ? "FGD: no extractor (--fgd FILE)" : extractor_line);
}

}  // namespace transgesture::fgd
