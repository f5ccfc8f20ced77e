#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>

#include "motion/motion_features.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

using namespace transgesture;
using Eigen::Vector3d;

namespace {
const std::string kData = TG_TEST_DATA;
constexpr double kPi = std::numbers::pi;

// GENEA skeleton with `frames` frames of random rotations (every joint) around the rest pose.
Motion random_genea(int frames, double spread_deg, unsigned seed) {
  Motion g = read_bvh(std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh");
  const int n = g.skeleton.NumChannels();
  std::vector<double> rest(g.Frame(0), g.Frame(0) + n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-spread_deg, spread_deg);
  g.num_frames = frames;
  g.values.resize(static_cast<size_t>(frames) * n);
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < n; ++c) g.Frame(f)[c] = (c % 6 >= 3) ? u(rng) : rest[c];
  return g;
}
}  // namespace

TEST(MotionFeatures, ExpmapsHandComputed) {
  Motion m = parse_bvh(
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT b\n{\nOFFSET 0 1 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.5\n90 0 0 0 -60 0\n0 0 0 0 0 180\n");
  const FrameMatrix e = motion_expmaps(m, {1, 0});  // joint order as given
  ASSERT_EQ(e.rows(), 2);
  ASSERT_EQ(e.cols(), 6);
  EXPECT_LT((e.block<1, 3>(0, 0).transpose() - Vector3d(0, -kPi / 3, 0)).norm(), 1e-12);
  EXPECT_LT((e.block<1, 3>(0, 3).transpose() - Vector3d(0, 0, kPi / 2)).norm(), 1e-12);
  EXPECT_NEAR((e.block<1, 3>(1, 0).norm()), kPi, 1e-12);
  EXPECT_NEAR(std::fabs(e(1, 2)), kPi, 1e-12);
}

TEST(MotionFeatures, ExpmapsReproduceRotationsAndAreContinuous) {
  const Motion w = read_bvh(kData + "/walk_120fps.bvh");
  std::vector<int> joints;
  for (size_t j = 0; j < w.skeleton.joints.size(); ++j)
    if (!w.skeleton.joints[j].end_site) joints.push_back(static_cast<int>(j));
  const FrameMatrix e = motion_expmaps(w, joints);
  ASSERT_EQ(e.rows(), w.num_frames);
  for (size_t k = 0; k < joints.size(); ++k) {
    const ChannelLayout l = channel_layout(w.skeleton.joints[joints[k]]);
    for (int f = 0; f < w.num_frames; ++f) {
      const Vector3d r = e.block<1, 3>(f, 3 * k).transpose();
      ASSERT_LT(rotation_distance(expmap_to_matrix(r), local_rotation(l, w.Frame(f))), 1e-9);
      if (f == 0 || r.norm() < 1e-6) continue;
      // No other representative r + 2πk·r̂ is closer to the previous frame.
      const Vector3d prev = e.block<1, 3>(f - 1, 3 * k).transpose();
      for (int kk : {-1, 1})
        EXPECT_LE((r - prev).norm(), (r + 2 * kPi * kk * r.normalized() - prev).norm() + 1e-12);
    }
  }
}

TEST(MotionFeatures, ResampleIntegerRatioTakesEveryKthFrame) {
  const Motion w = read_bvh(kData + "/walk_120fps.bvh");  // Frame Time 0.008333
  const Motion r = resample_motion(w, 30);
  EXPECT_EQ(r.num_frames, (1064 - 1) / 4 + 1);
  EXPECT_DOUBLE_EQ(r.frame_time, 4 * 0.008333);
  const int n = w.skeleton.NumChannels();
  for (int f = 0; f < r.num_frames; ++f)
    for (int c = 0; c < n; ++c) ASSERT_EQ(r.Frame(f)[c], w.Frame(4 * f)[c]);
  const Motion same = resample_motion(w, w.FrameRate());
  EXPECT_EQ(same.values, w.values);
  EXPECT_THROW(resample_motion(w, 0), Error);
}

TEST(MotionFeatures, ResampleNonIntegerInterpolates) {
  // 10 fps, 3 frames: the root translates linearly and spins about Z at 30°/frame.
  Motion m = parse_bvh(
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n"
      "0 0 0 0 0 0\n10 0 -4 30 0 0\n20 0 -8 60 0 0\n");
  const Motion r = resample_motion(m, 25);  // t = 0, 0.04, ..., 0.2
  ASSERT_EQ(r.num_frames, 6);
  EXPECT_DOUBLE_EQ(r.frame_time, 0.04);
  for (int f = 0; f < 6; ++f) {
    EXPECT_NEAR(r.Frame(f)[0], 4.0 * f, 1e-9);
    EXPECT_NEAR(r.Frame(f)[2], -1.6 * f, 1e-9);
    EXPECT_NEAR(r.Frame(f)[3], 12.0 * f, 1e-9);  // slerp about one axis is linear in angle
    EXPECT_NEAR(r.Frame(f)[4], 0, 1e-9);
  }
}

TEST(MotionFeatures, ResampleSlerpIsGeodesic) {
  Motion g = random_genea(3, 40, 5);
  g.frame_time = 0.1;
  const Motion r = resample_motion(g, 4);  // 10 fps -> 4 fps: t = 0, 2.5 source frames
  ASSERT_EQ(r.num_frames, 1);  // 2 frames would need t = 2.5 > 2 (last source frame)
  const Motion r2 = resample_motion(g, 12.5);  // t = 0, 0.8, 1.6 (in source frames)
  ASSERT_EQ(r2.num_frames, 3);
  for (size_t j = 0; j < g.skeleton.joints.size(); ++j) {
    const ChannelLayout l = channel_layout(g.skeleton.joints[j]);
    if (l.num_rot != 3) continue;
    const Eigen::Matrix3d a = local_rotation(l, g.Frame(0)), b = local_rotation(l, g.Frame(1)),
                          c = local_rotation(l, r2.Frame(1));
    // On the geodesic from a to b at 80% of the way.
    EXPECT_NEAR(rotation_distance(a, c), 0.8 * rotation_distance(a, b), 1e-9);
    EXPECT_NEAR(rotation_distance(c, b), 0.2 * rotation_distance(a, b), 1e-9);
  }
}

TEST(MotionFeatures, NormalisationMapsToUnitRangeAndInverts) {
  FrameMatrix a(3, 3), b(2, 3);
  a << 1, 5, 7, 2, 5, -1, 3, 5, 0;
  b << 4, 5, 2, 5, 5, 1;
  const NormStats s = fit_norm_stats({a, b});
  // Column 0: values 1..5, mean 3, max deviation 2. Column 1 is constant: the minimum scale.
  EXPECT_DOUBLE_EQ(s.mean[0], 3);
  EXPECT_DOUBLE_EQ(s.scale[0], 2);
  EXPECT_DOUBLE_EQ(s.mean[1], 5);
  EXPECT_DOUBLE_EQ(s.scale[1], kMinNormScale);
  // Errors on a constant dimension come back (almost) as its constant value.
  FrameMatrix noisy = s.normalize(a);
  noisy(0, 1) += 0.05;
  EXPECT_NEAR(s.denormalize(noisy)(0, 1), 5.0, 1e-7);
  EXPECT_DOUBLE_EQ(s.mean[2], 9.0 / 5);
  EXPECT_DOUBLE_EQ(s.scale[2], 7 - 9.0 / 5);
  const FrameMatrix za = s.normalize(a), zb = s.normalize(b);
  EXPECT_LE(std::max(za.cwiseAbs().maxCoeff(), zb.cwiseAbs().maxCoeff()), 1.0);
  EXPECT_DOUBLE_EQ(za(0, 0), -1);
  EXPECT_DOUBLE_EQ(zb(1, 0), 1);
  EXPECT_DOUBLE_EQ(za(0, 2), 1);
  EXPECT_EQ(za.col(1).cwiseAbs().maxCoeff(), 0);
  EXPECT_LT((s.denormalize(za) - a).cwiseAbs().maxCoeff(), 1e-14);
  const NormStats back = NormStats::from_json(nlohmann::json::parse(s.to_json().dump()), "stats.json");
  EXPECT_EQ(back.mean, s.mean);
  EXPECT_EQ(back.scale, s.scale);
  EXPECT_THROW(s.normalize(FrameMatrix(1, 2)), Error);
}

TEST(MotionFeatures, NormStatsJsonErrorsNameTheField) {
  auto err = [](const char* text) {
    try {
      NormStats::from_json(nlohmann::json::parse(text), "s.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(err(R"({"mean": [1]})").find("s.json: field 'scale'"), std::string::npos);
  EXPECT_NE(err(R"({"mean": [1, 2], "scale": [1]})").find("'scale' has 1"), std::string::npos);
  EXPECT_NE(err(R"({"mean": [1], "scale": [0]})").find("'scale'[0]"), std::string::npos);
  EXPECT_NE(err(R"({"mean": ["x"], "scale": [1]})").find("'mean'"), std::string::npos);
  EXPECT_THROW(fit_norm_stats({}), Error);
}

TEST(MotionFeatures, InversePathRebuildsTheMotion) {
  const Motion g = random_genea(20, 170, 11);
  const std::vector<int> joints = resolve_joint_set(g.skeleton, "upper-body");
  const FrameMatrix e = motion_expmaps(g, joints);
  const Motion rest = read_bvh(std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh");
  const std::vector<double> tmpl = template_frame(rest, TemplatePose::RestFrame);
  const Motion back = motion_from_expmaps(g.skeleton, tmpl, joints, e, g.frame_time);
  ASSERT_EQ(back.num_frames, 20);
  std::vector<bool> predicted(g.skeleton.NumChannels(), false);
  for (int j : joints) {
    const ChannelLayout l = channel_layout(g.skeleton.joints[j]);
    for (int c : l.rot_col) predicted[c] = true;
    for (int f = 0; f < 20; ++f)
      EXPECT_LT(rotation_distance(local_rotation(l, g.Frame(f)), local_rotation(l, back.Frame(f))), 1e-9);
  }
  for (int f = 0; f < 20; ++f)
    for (int c = 0; c < g.skeleton.NumChannels(); ++c)
      if (!predicted[c]) {
        ASSERT_EQ(back.Frame(f)[c], tmpl[c]) << c;
      }
  // And the features of the rebuilt motion are the features we started from.
  EXPECT_LT((motion_expmaps(back, joints) - e).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(MotionFeatures, InverseEulerCurvesHaveNoWraps) {
  // One joint spinning about Z past 180°: the written Zrotation keeps increasing.
  Motion m = parse_bvh(
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n");
  FrameMatrix e(40, 3);
  for (int f = 0; f < 40; ++f) e.row(f) << 0, 0, f * 10.0 * kPi / 180;  // 0..390°
  const Motion back = motion_from_expmaps(m.skeleton, template_frame(m, TemplatePose::RestFrame), {0}, e, 0.1);
  for (int f = 0; f < 40; ++f) EXPECT_NEAR(back.Frame(f)[0], 10.0 * f, 1e-9);
}

TEST(MotionFeatures, TemplateMeanAndInverseErrors) {
  Motion m = parse_bvh(
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 4 Xposition Zrotation Xrotation Yrotation\n"
      "JOINT b\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n"
      "1 2 3 4 5\n3 4 5 6 7\n");
  EXPECT_EQ(template_frame(m, TemplatePose::Mean), (std::vector<double>{2, 3, 4, 5, 6}));
  EXPECT_EQ(template_frame(m, TemplatePose::RestFrame), (std::vector<double>{1, 2, 3, 4, 5}));
  const std::vector<double> t = template_frame(m, TemplatePose::RestFrame);
  EXPECT_THROW(motion_from_expmaps(m.skeleton, t, {1}, FrameMatrix::Zero(2, 3), 0.1), Error);  // 1 rotation
  EXPECT_THROW(motion_from_expmaps(m.skeleton, t, {0}, FrameMatrix::Zero(2, 6), 0.1), Error);  // columns
  EXPECT_THROW(motion_from_expmaps(m.skeleton, {1, 2}, {0}, FrameMatrix::Zero(2, 3), 0.1), Error);
  const Motion ok = motion_from_expmaps(m.skeleton, t, {0}, FrameMatrix::Zero(2, 3), 0.1);
  EXPECT_EQ(ok.Frame(1)[0], 1);
  EXPECT_EQ(ok.Frame(1)[4], 5);
  EXPECT_EQ(ok.Frame(1)[1], 0);
}

namespace {
std::filesystem::path cli_temp(const std::string& name) {
  const std::filesystem::path root = transgesture::test::scratch_root("tg_mf");
  std::filesystem::create_directories(root);
  return root / name;
}
int run_cli(const std::string& args) { return std::system((std::string(TG_CLI_PATH) + " " + args + " 2>/dev/null").c_str()); }
}  // namespace

TEST(MotionFeaturesCli, FeaturesMotionWritesExpmaps) {
  const Motion g = random_genea(8, 60, 21);
  const auto bvh = cli_temp("in.bvh"), out = cli_temp("m.npy");
  write_bvh(bvh, g);
  ASSERT_EQ(run_cli("features motion " + bvh.string() + " --out " + out.string()), 0);
  const Motion reread = read_bvh(bvh);
  const FrameMatrix want = motion_expmaps(reread, resolve_joint_set(reread.skeleton, "upper-body"));
  const NpyArray a = read_npy(out);
  ASSERT_EQ(a.shape, (std::vector<size_t>{8, 54}));
  for (size_t i = 0; i < a.data.size(); ++i) ASSERT_EQ(a.data[i], static_cast<float>(want.data()[i]));
  // --fps halves the frames (30 -> 15 fps: every 2nd frame), --joints all gives 83 joints.
  ASSERT_EQ(run_cli("features motion " + bvh.string() + " --out " + out.string() + " --fps 15 --joints all"), 0);
  EXPECT_EQ(read_npy(out).shape, (std::vector<size_t>{4, 3 * 83}));
  // An unknown joint set fails with exit code != 0; the walk's Mixamo-style names resolve
  // upper-body to its 10 joints (joint_sets.hpp).
  EXPECT_NE(run_cli("features motion " + bvh.string() + " --out " + out.string() + " --joints nope"), 0);
  ASSERT_EQ(run_cli("features motion " + kData + "/walk_120fps.bvh --out " + out.string()), 0);
  EXPECT_EQ(read_npy(out).shape, (std::vector<size_t>{1064, 3 * 10}));
  std::filesystem::remove(bvh);
  std::filesystem::remove(out);
}

TEST(MotionFeaturesCli, FeaturesPositionsWritesPositionsAndNames) {
  const auto out = cli_temp("p.npy");
  ASSERT_EQ(run_cli("features positions " + kData + "/walk_120fps.bvh --out " + out.string() + " --fps 30"), 0);
  const Motion w = resample_motion(read_bvh(kData + "/walk_120fps.bvh"), 30);
  const FrameMatrix want = joint_positions(w);
  const NpyArray a = read_npy(out);
  ASSERT_EQ(a.shape, (std::vector<size_t>{266, 90}));
  for (size_t i = 0; i < a.data.size(); ++i) ASSERT_EQ(a.data[i], want.data()[i]);
  const std::string names = read_file(cli_temp("p.joints.txt"));
  EXPECT_EQ(names.rfind("Hips\nSpine\nHead\nHead_Nub\n", 0), 0u) << names.substr(0, 40);
  EXPECT_EQ(std::count(names.begin(), names.end(), '\n'), 30);
  std::filesystem::remove(out);
  std::filesystem::remove(cli_temp("p.joints.txt"));
}
