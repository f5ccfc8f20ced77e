// Evaluation metrics: hand-computed kinematics, Hellinger distances, exp-map statistics,
// pairing and alignment, folder matching and the CLI's JSON.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "data/synth.hpp"
#include "eval/metrics.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace tg = transgesture;
namespace fs = std::filesystem;

namespace {

const char* kTiny = R"(HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT arm
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.0333333
0 0 0 0 0 0 0 0 0
)";

// `frames` frames at 30 fps; hips X = x(t), arm Zrotation = z(t) degrees, t in seconds.
template <class X, class Z>
tg::Motion tiny(int frames, X x, Z z) {
  tg::Motion m = tg::parse_bvh(kTiny, "tiny");
  m.frame_time = 1.0 / 30.0;
  m.num_frames = frames;
  m.values.assign(9 * frames, 0.0);
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    m.Frame(f)[0] = x(t);
    m.Frame(f)[6] = z(t);
  }
  return m;
}

fs::path joint_file() {
  const fs::path p = fs::temp_directory_path() / "tg_metrics_arm.txt";
  tg::write_file_atomic(p, "arm\n");
  return p;
}

tg::Motion synth_motion(int index) {
  tg::SynthConfig c;
  c.take_minutes = 0.05;  // 3 s
  return tg::synth_take(c, index, 7 + index).motion;
}

}  // namespace

TEST(Kinematics, ConstantVelocityHasNoAccelerationOrJerkAndOneSpeed) {
  tg::FrameMatrix p(12, 6);
  for (int t = 0; t < 12; ++t) p.row(t) << 1 + 0.3 * t, 2 - 0.4 * t, 5, -1, 0.1 * t, 0;
  EXPECT_NEAR(tg::average_acceleration(p, 30), 0, 1e-9);
  EXPECT_NEAR(tg::average_jerk(p, 30), 0, 1e-9);
  const std::vector<double> v = tg::joint_speeds(p, 30);
  ASSERT_EQ(v.size(), 22u);  // 11 steps x 2 joints
  for (size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], (i % 2 ? 0.1 : 0.5) * 30, 1e-9);
}

TEST(Kinematics, QuadraticGivesExactAccelerationCubicExactJerk) {
  const double fps = 30;
  tg::FrameMatrix q(20, 3), c(20, 3);
  for (int f = 0; f < 20; ++f) {
    const double t = f / fps;
    q.row(f) << 0.5 * 3 * t * t, 0.5 * 4 * t * t, 7;  // |a| = 5 cm/s²
    c.row(f) << 2 * t * t * t, 0, 0;                  // jerk 12 cm/s³
  }
  EXPECT_NEAR(tg::average_acceleration(q, fps), 5.0, 1e-8);
  EXPECT_NEAR(tg::average_jerk(q, fps), 0.0, 1e-6);
  EXPECT_NEAR(tg::average_jerk(c, fps), 12.0, 1e-6);
}

TEST(Hellinger, IdenticalZeroDisjointOneHalfOverlapKnown) {
  const std::vector<double> a = {0.01, 0.02, 0.3, 1.7};
  EXPECT_NEAR(tg::hellinger_distance(a, a, 0.05), 0.0, 1e-12);
  EXPECT_NEAR(tg::hellinger_distance({0.01, 0.02}, {1.0, 1.01}, 0.05), 1.0, 1e-12);
  // p = (1, 0, ...), q = (1/2, ..., 1/2): BC = sqrt(1/2)
  EXPECT_NEAR(tg::hellinger_distance({0.01, 0.01}, {0.01, 0.2}, 0.05), std::sqrt(1 - std::sqrt(0.5)), 1e-12);
  // Same bin, different values: the histogram cannot tell them apart.
  EXPECT_NEAR(tg::hellinger_distance({0.01}, {0.04}, 0.05), 0.0, 1e-12);
  EXPECT_THROW(tg::hellinger_distance({}, a, 0.05), tg::Error);
  EXPECT_THROW(tg::hellinger_distance(a, {1e12}, 0.05), tg::Error);  // absurd bin count
}

TEST(ExpmapStats, HandComputed) {
  tg::FrameMatrix e(2, 2);
  e << 0, 1, 2, 5;
  const tg::ExpmapStats s = tg::expmap_stats(e);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.std, (1.0 + 2.0) / 2);  // population std of {0,2} and {1,5}
}

TEST(Evaluate, IdenticalMotionGivesZeroDistanceAndRatioOne) {
  const tg::Motion m = synth_motion(0);
  const tg::EvalReport r = tg::evaluate_motions({"a"}, {m}, {m}, {});
  ASSERT_EQ(r.clips.size(), 1u);
  const tg::EvalMetrics& c = r.clips[0];
  EXPECT_EQ(c.frames, m.num_frames);
  EXPECT_NEAR(c.hellinger_speed, 0, 1e-12);
  EXPECT_NEAR(c.std_ratio, 1, 1e-12);
  EXPECT_NEAR(c.mean_abs_diff, 0, 1e-15);
  EXPECT_NEAR(c.std_abs_diff, 0, 1e-15);
  EXPECT_GT(c.gt.std, 0);
  EXPECT_GT(c.gt_jerk, 0);
  EXPECT_DOUBLE_EQ(c.pred_jerk, c.gt_jerk);
  EXPECT_DOUBLE_EQ(c.pred_accel, c.gt_accel);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Evaluate, ScaledRotationScalesStdAndMean) {
  // A single-axis rotation's exp map is the angle, so doubling it doubles mean and std.
  auto gt = tiny(60, [](double) { return 0.0; }, [](double t) { return 10 + 20 * std::sin(3 * t); });
  auto pred = tiny(60, [](double) { return 0.0; }, [](double t) { return 2 * (10 + 20 * std::sin(3 * t)); });
  tg::EvalConfig cfg;
  cfg.joints = joint_file().string();
  const tg::EvalMetrics c = tg::evaluate_motions({"s"}, {pred}, {gt}, cfg).clips[0];
  EXPECT_NEAR(c.std_ratio, 2.0, 1e-9);
  EXPECT_NEAR(c.pred.mean, 2 * c.gt.mean, 1e-12);
  EXPECT_NEAR(c.mean_abs_diff, c.gt.mean, 1e-12);
  EXPECT_NEAR(c.std_abs_diff, c.gt.std, 1e-12);
}

TEST(Evaluate, PositionMeasuresOnHandMadeTrajectories) {
  // hips and arm (the non-end-site joints) translate together: x = 0.5·6·t² (accel 6 cm/s²).
  auto pred = tiny(30, [](double t) { return 3 * t * t; }, [](double) { return 0.0; });
  // Constant speed 0.2 cm/s in the ground truth: a disjoint speed histogram.
  auto gt = tiny(30, [](double t) { return 0.2 * t; }, [](double) { return 0.0; });
  tg::EvalConfig cfg;
  cfg.joints = joint_file().string();
  const tg::EvalMetrics c = tg::evaluate_motions({"k"}, {pred}, {gt}, cfg).clips[0];
  EXPECT_NEAR(c.pred_accel, 6.0, 1e-6);
  EXPECT_NEAR(c.pred_jerk, 0.0, 1e-3);
  EXPECT_NEAR(c.gt_accel, 0.0, 1e-6);
  EXPECT_NEAR(c.gt_jerk, 0.0, 1e-3);
  // pred step speeds are (2f + 1) · 0.1 cm/s = 0.1, 0.3, 0.5, ...: never in 0.2's bin.
  EXPECT_NEAR(c.hellinger_speed, 1.0, 1e-12);
}

TEST(Evaluate, MisalignedFrameCountsWarnAndUseShorter) {
  const tg::Motion m = synth_motion(1);
  tg::Motion shorter = m;
  shorter.num_frames = m.num_frames - 7;
  shorter.values.resize(static_cast<size_t>(shorter.num_frames) * m.skeleton.NumChannels());
  const tg::EvalReport r = tg::evaluate_motions({"m"}, {m}, {shorter}, {});
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("frame counts differ"), std::string::npos);
  EXPECT_EQ(r.clips[0].frames, shorter.num_frames);
  EXPECT_NEAR(r.clips[0].hellinger_speed, 0, 1e-12);  // the common part is identical
}

TEST(Evaluate, OtherFrameRateIsResampledTo30) {
  const tg::Motion m = synth_motion(2);
  tg::Motion fast = m;  // 60 fps: every frame twice, so taking every 2nd frame gives m back
  fast.frame_time = 1.0 / 60;
  fast.num_frames = 2 * m.num_frames;
  fast.values.clear();
  for (int f = 0; f < m.num_frames; ++f)
    for (int k = 0; k < 2; ++k) fast.values.insert(fast.values.end(), m.Frame(f), m.Frame(f) + m.skeleton.NumChannels());
  const tg::EvalMetrics c = tg::evaluate_motions({"r"}, {fast}, {m}, {}).clips[0];
  EXPECT_EQ(c.frames, m.num_frames);
  EXPECT_NEAR(c.hellinger_speed, 0, 1e-12);
}

TEST(Evaluate, OverallPoolsFramesOfAllClips) {
  auto a = tiny(20, [](double t) { return 3 * t * t; }, [](double) { return 0.0; });    // accel 6
  auto b = tiny(40, [](double t) { return 0.5 * t * t; }, [](double) { return 0.0; });  // accel 1
  tg::EvalConfig cfg;
  cfg.joints = joint_file().string();
  const tg::EvalReport r = tg::evaluate_motions({"a", "b"}, {a, b}, {a, b}, cfg);
  EXPECT_EQ(r.overall.frames, 60);
  EXPECT_NEAR(r.overall.pred_accel, (18 * 6.0 + 38 * 1.0) / 56, 1e-6);  // weighted by 2nd differences
  EXPECT_NEAR(r.overall.hellinger_speed, 0, 1e-12);
  EXPECT_THROW(tg::evaluate_motions({"x"}, {tiny(3, [](double) { return 0.0; }, [](double) { return 0.0; })},
                                    {a}, cfg),
               tg::Error);  // 3 aligned frames: no jerk
}

namespace {
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(Evaluate, FoldersMatchedByStem) {
  const fs::path p = fresh_dir("tg_metrics_pred"), g = fresh_dir("tg_metrics_gt");
  const tg::Motion m = synth_motion(0), n = synth_motion(1);
  tg::write_bvh(p / "a.bvh", m);
  tg::write_bvh(p / "b.bvh", m);
  tg::write_bvh(g / "a.bvh", n);
  tg::write_bvh(g / "c.bvh", n);
  const tg::EvalReport r = tg::evaluate_paths(p, g, {});
  ASSERT_EQ(r.clips.size(), 1u);
  EXPECT_EQ(r.clips[0].name, "a");
  EXPECT_EQ(r.unmatched_pred, std::vector<std::string>{"b"});
  EXPECT_EQ(r.unmatched_gt, std::vector<std::string>{"c"});
  EXPECT_GT(r.clips[0].hellinger_speed, 0.01);  // different takes
  fs::remove(g / "a.bvh");
  EXPECT_THROW(tg::evaluate_paths(p, g, {}), tg::Error);  // nothing matches
  EXPECT_THROW(tg::evaluate_paths(p / "missing", g, {}), tg::Error);
  tg::EvalConfig bad;
  bad.bin_width = 0;
  EXPECT_THROW(bad.Validate(), tg::Error);
}

TEST(EvaluateCli, WritesJsonThatParsesBack) {
  const fs::path p = fresh_dir("tg_metrics_cli_pred"), g = fresh_dir("tg_metrics_cli_gt");
  const tg::Motion m = synth_motion(0);
  tg::write_bvh(p / "take.bvh", m);
  tg::write_bvh(g / "take.bvh", m);
  const fs::path json = fs::temp_directory_path() / "tg_metrics_cli.json";
  fs::remove(json);
  const std::string cli = TG_CLI_PATH;
  ASSERT_EQ(std::system((cli + " evaluate --pred " + p.string() + " --gt " + g.string() + " --json " + json.string() +
                         " > /dev/null").c_str()),
            0);
  const nlohmann::json j = nlohmann::json::parse(tg::read_file(json));
  ASSERT_EQ(j["clips"].size(), 1u);
  EXPECT_EQ(j["clips"][0]["name"], "take");
  EXPECT_EQ(j["overall"]["frames"], m.num_frames);
  EXPECT_NEAR(j["overall"]["positions"]["hellinger_speed"].get<double>(), 0, 1e-12);
  EXPECT_NEAR(j["overall"]["expmap"]["std_ratio"].get<double>(), 1, 1e-12);
  EXPECT_GT(j["overall"]["positions"]["gt_jerk"].get<double>(), 0);
  // A shorter ground truth: aligned, with the warning on stderr.
  tg::Motion shorter = m;
  shorter.num_frames = m.num_frames - 5;
  shorter.values.resize(static_cast<size_t>(shorter.num_frames) * m.skeleton.NumChannels());
  tg::write_bvh(g / "take.bvh", shorter);
  const fs::path err = fs::temp_directory_path() / "tg_metrics_cli.err";
  ASSERT_EQ(std::system((cli + " evaluate --pred " + p.string() + " --gt " + g.string() + " --json " + json.string() +
                         " > /dev/null 2> " + err.string()).c_str()),
            0);
  EXPECT_NE(tg::read_file(err).find("warning: take: frame counts differ"), std::string::npos) << tg::read_file(err);
  const nlohmann::json j2 = nlohmann::json::parse(tg::read_file(json));
  EXPECT_EQ(j2["overall"]["frames"], shorter.num_frames);
  EXPECT_EQ(j2["warnings"].size(), 1u);
  EXPECT_NE(std::system((cli + " evaluate --pred " + p.string() + " --gt /nonexistent 2>/dev/null").c_str()), 0);
  EXPECT_NE(std::system((cli + " evaluate --pred " + p.string() + " --gt " + g.string() +
                         " --bin-width -1 2>/dev/null >/dev/null").c_str()),
            0);
}
