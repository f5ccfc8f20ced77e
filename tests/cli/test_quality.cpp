// Learning quality gate: the README's demo (synthetic corpus, demo-sized training, generation
// for held-out speech) must learn the task, not just run. Takes a few minutes on 2 cores.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "data/dataset.hpp"
#include "motion/skeleton.hpp"
#include "train/train.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/bvh.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

const fs::path& demo_dir() {
  static const fs::path dir = [] {
    const fs::path d = test::fresh_dir("tg_quality", "demo"), log = d.parent_path() / "demo.log";
    const std::string cmd = std::string(TG_CLI_PATH) + " demo --no-render --out " + d.string() + " > " + log.string() + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << "demo failed; log: " << log.string();
    return d;
  }();
  return dir;
}

// Last row of metrics.csv as column -> value.
std::map<std::string, double> last_metrics(const fs::path& csv) {
  std::istringstream in(read_file(csv));
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  std::map<std::string, double> row;
  std::istringstream h(header), v(last);
  std::string name, value;
  while (std::getline(h, name, ',') && std::getline(v, value, ',')) row[name] = std::atof(value.c_str());
  return row;
}

// Arm activity: height of both wrists (cm, summed). The synthetic speakers raise their hands
// into a ready pose while speaking and let them fall to rest in pauses.
std::vector<double> wrist_height(const Motion& m) {
  const FrameMatrix p = joint_positions(m);
  std::vector<double> h(m.num_frames, 0.0);
  for (const char* name : {"b_l_wrist", "b_r_wrist"}) {
    const int j = m.skeleton.Require(name);
    for (int f = 0; f < m.num_frames; ++f) h[f] += p(f, 3 * j + 1);
  }
  return h;
}

std::vector<double> moving_average(const std::vector<double>& x, int w) {
  std::vector<double> y(x.size(), 0.0);
  for (size_t i = 0; i < x.size(); ++i) {
    const size_t a = i >= static_cast<size_t>(w / 2) ? i - w / 2 : 0, b = std::min(x.size(), i + w / 2 + 1);
    for (size_t k = a; k < b; ++k) y[i] += x[k] / (b - a);
  }
  return y;
}

// RMS of the audio in each frame's 1/fps window.
std::vector<double> frame_energy(const Audio& a, double fps, int frames) {
  std::vector<double> e(frames, 0.0);
  const double hop = a.sample_rate / fps;
  for (int f = 0; f < frames; ++f) {
    const size_t b = static_cast<size_t>(f * hop), end = std::min(a.samples.size(), static_cast<size_t>((f + 1) * hop));
    double sq = 0;
    for (size_t i = b; i < end; ++i) sq += a.samples[i] * a.samples[i];
    e[f] = end > b ? std::sqrt(sq / (end - b)) : 0.0;
  }
  return e;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b, int lag) {
  const int n = static_cast<int>(std::min(a.size(), b.size())) - lag;
  double ma = 0, mb = 0;
  for (int i = 0; i < n; ++i) ma += a[i], mb += b[i + lag];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (int i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i + lag] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i + lag] - mb) * (b[i + lag] - mb);
  }
  return sab / std::sqrt(saa * sbb + 1e-300);
}

// Best correlation of 1-s averaged audio energy with arm activity up to 0.5 s later.
double best_lagged_correlation(const std::vector<double>& energy, const std::vector<double>& activity) {
  const std::vector<double> e = moving_average(energy, 30);
  double best = -1;
  for (int lag = 0; lag <= 15; ++lag) best = std::max(best, correlation(e, activity, lag));
  return best;
}

void check_validation_mse_below_mean_pose() {
  const auto m = last_metrics(demo_dir() / "run/metrics.csv");
  ASSERT_TRUE(m.count("val_mse"));
  // Mean-pose baseline: predicting 0 in the normalised space, i.e. the mean of z^2 on val.
  const DatasetCache cache = read_cache(demo_dir() / "cache");
  const TrainData data = load_train_data(cache, 256, 256);
  double sq = 0;
  for (float v : data.val.y) sq += static_cast<double>(v) * v;
  const double baseline = sq / data.val.y.size();
  ::testing::Test::RecordProperty("val_mse", std::to_string(m.at("val_mse")));
  ::testing::Test::RecordProperty("mean_pose_mse", std::to_string(baseline));
  EXPECT_LT(m.at("val_mse"), 0.8 * baseline) << "baseline " << baseline;
}

void check_generated_std_at_least_half_of_ground_truth() {
  const nlohmann::json ev = nlohmann::json::parse(read_file(demo_dir() / "evaluation.json"));
  const double ratio = ev["overall"]["expmap"]["std_ratio"].get<double>();
  ::testing::Test::RecordProperty("std_ratio", std::to_string(ratio));
  EXPECT_GE(ratio, 0.5);
  EXPECT_LE(ratio, 2.0);
}

void check_arm_motion_follows_audio_energy() {
  const fs::path gen = demo_dir() / "generated/val/val_2022_v1_000.bvh";
  const Motion m = read_bvh(gen);
  const std::vector<double> activity = wrist_height(m);
  const Audio own = read_audio(demo_dir() / "corpus/val/wav/val_2022_v1_000.wav");
  const Audio other = read_audio(demo_dir() / "corpus/val/wav/val_2022_v1_001.wav");
  const double r_own = best_lagged_correlation(frame_energy(own, m.FrameRate(), m.num_frames), activity);
  const double r_other = best_lagged_correlation(frame_energy(other, m.FrameRate(), m.num_frames), activity);
  ::testing::Test::RecordProperty("corr_own_audio", std::to_string(r_own));
  ::testing::Test::RecordProperty("corr_other_audio", std::to_string(r_other));
  EXPECT_GT(r_own, 0.5);
  EXPECT_GT(r_own, r_other + 0.3) << "the motion should follow its own audio, not any audio";
}

// The field's measures beside their baselines (issue 14's bar): FGD(gt, other half) <
// FGD(gt, model) < FGD(gt, mean pose); the model's beat consistency beats the mismatched
// control's (another clip's ground truth on this clip's audio), and a frozen pose has no beats.
void check_fgd_and_beat_consistency_against_baselines() {
  const nlohmann::json ev = nlohmann::json::parse(read_file(demo_dir() / "evaluation.json"));
  std::map<std::string, nlohmann::json> row;
  for (const auto& r : ev["field"]["rows"]) row[r["name"].get<std::string>()] = r;
  ASSERT_TRUE(row.count("model") && row.count("gt (other half)") && row.count("mean pose") && row.count("mismatched gt"));
  const double half = row["gt (other half)"]["fgd"], model = row["model"]["fgd"], mean_pose = row["mean pose"]["fgd"];
  ::testing::Test::RecordProperty("fgd_model", std::to_string(model));
  EXPECT_LT(half, model);
  EXPECT_LT(model, mean_pose);
  const double bc_model = row["model"]["beat_consistency"], bc_mismatched = row["mismatched gt"]["beat_consistency"];
  ::testing::Test::RecordProperty("beat_consistency_model", std::to_string(bc_model));
  EXPECT_GT(bc_model, bc_mismatched);
  EXPECT_EQ(row["mean pose"]["beat_consistency"].get<double>(), 0.0);
}

// Issue 18's real-speech specificity on the 12 held-out espeak-ng clips (clean): the hand
// height follows the clip's own loudness more than the other clips' (their mean, the chance
// level) by 0.1. Measured: the demo model 0.56 / 0.32, the pulse-corpus model 0.72 / 0.32; a
// model trained with every take's audio moved to another take 0.26 / 0.23, which fails. The
// wrist speed's specificity is not checked: no demo-sized model has it yet (README).
void check_heldout_speech_height_follows_its_own_loudness() {
  const fs::path p = demo_dir() / "response.json";
  ASSERT_TRUE(fs::exists(p)) << "no response.json: the demo's held-out speech needs espeak-ng (scripts/setup)";
  const nlohmann::json m = nlohmann::json::parse(read_file(p))["clean"]["mean"];
  const double own = m["height_own"], other = m["height_mismatched"];
  ::testing::Test::RecordProperty("heldout_height_own", std::to_string(own));
  ::testing::Test::RecordProperty("heldout_height_mismatched", std::to_string(other));
  EXPECT_GT(own, other + 0.1) << "held-out espeak-ng speech: the hand height should follow the clip's own loudness";
}

// The demo numbers its steps "[k/n]": with --no-render the count must leave out the renders.
void check_step_counter_counts_the_steps_run() {
  std::istringstream log(read_file(demo_dir().string() + ".log"));
  std::string line;
  int expected = 1, total = -1;
  while (std::getline(log, line)) {
    int k = 0, n = 0;
    if (std::sscanf(line.c_str(), "[%d/%d]", &k, &n) != 2) continue;
    EXPECT_EQ(k, expected++) << line;
    if (total < 0) total = n;
    EXPECT_EQ(n, total) << line;
  }
  EXPECT_GT(total, 0) << "no numbered steps in the demo log";
  EXPECT_EQ(expected - 1, total) << "the demo announced " << total << " steps but ran " << expected - 1;
}

}  // namespace

// One test, so that ctest (a process per test) runs the few-minute demo once.
TEST(Quality, DemoLearnsTheTask) {
  ASSERT_TRUE(fs::exists(demo_dir() / "run/model.safetensors"));
  check_validation_mse_below_mean_pose();
  check_generated_std_at_least_half_of_ground_truth();
  check_arm_motion_follows_audio_energy();
  check_step_counter_counts_the_steps_run();
  check_fgd_and_beat_consistency_against_baselines();
  check_heldout_speech_height_follows_its_own_loudness();
}
