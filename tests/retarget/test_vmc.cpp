// VMC out end to end: `stream --vmc` on a short clip sends one OSC bundle per frame to a
// receiver on loopback (its messages decoded by liblo); the received local rotations, applied
// to the normalised humanoid, point every bone where forward kinematics of the BVH that
// `generate` writes points it (<= 1 degree); `generate --to` writes what the library retargets.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "cli/cli_run.hpp"
#include "model/model_file.hpp"
#include "retarget/retarget_support.hpp"
#include "retarget/unity.hpp"
#include "retarget/vmc_receiver.hpp"
#include "support/temp_dir.hpp"
#include "transgesture/audio.hpp"

using namespace transgesture;
using namespace transgesture::test;

namespace {

// A small model with visible motion and a 1 s clip (WAV and raw s16le), made once.
const std::filesystem::path& clip_dir() {
  static const std::filesystem::path d = [] {
    const auto d = fresh_dir("tg_vmc", "clip");
    ModelConfig c;
    c.hidden = 32;
    ModelBundle mb = untrained_model(c, 5);
    mb.output_stats.scale.assign(mb.output_stats.scale.size(), 0.4);  // visible motion from random weights
    save_model(d / "m.safetensors", mb);
    Audio a;
    a.sample_rate = 16000;
    std::vector<int16_t> pcm;
    for (int i = 0; i < 16000; ++i) {
      a.samples.push_back(float(0.3 * std::sin(2 * M_PI * 180 * i / 16000.0) * std::sin(2 * M_PI * 2 * i / 16000.0)));
      pcm.push_back(int16_t(std::lround(a.samples.back() * 32767)));
    }
    write_wav(d / "a.wav", a);
    std::ofstream(d / "a.raw", std::ios::binary).write(reinterpret_cast<const char*>(pcm.data()), pcm.size() * 2);
    return d;
  }();
  return d;
}

}  // namespace

TEST(Vmc, StreamSendsTheGeneratedPoseToAReceiver) {
  const auto& d = clip_dir();
  Receiver rx;
  const std::string m = (d / "m.safetensors").string();
  const std::string cmd = std::string("'") + TG_CLI_PATH + "' stream --model '" + m + "' --vmc 127.0.0.1:" +
                          std::to_string(rx.Port()) + " < '" + (d / "a.raw").string() + "' > '" +
                          (d / "frames.jsonl").string() + "' 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::vector<std::vector<char>> got = rx.Stop();
  const CliRun g = run_cli("generate --model '" + m + "' --audio '" + (d / "a.wav").string() + "' --fps model --out '" +
                           (d / "g.bvh").string() + "'");
  ASSERT_EQ(g.status, 0) << g.err;
  const Motion bvh = read_bvh(d / "g.bvh");
  ASSERT_EQ(got.size(), size_t(bvh.num_frames));  // one bundle per frame, none lost on loopback

  HumanoidRig rig(bvh.skeleton, builtin_humanoid_map(bvh.skeleton), bvh.Frame(0));
  const auto& bones = human_bones();
  double worst = 0, moved = 0;
  for (size_t k = 0; k < got.size(); ++k) {
    const VmcFrame f = decode_bundle(got[k]);
    EXPECT_TRUE(f.root);
    EXPECT_EQ(f.ok, 1);
    EXPECT_NEAR(f.time, k / 30.0, 1e-4);
    const auto expect = segment_directions(rig, bvh.Frame(int(k)));
    std::vector<Eigen::Quaterniond> world(bones.size(), Eigen::Quaterniond::Identity());
    int received = 0;
    for (size_t b = 0; b < bones.size(); ++b) {
      const auto it = f.bones.find(bones[b].name);
      const Eigen::Quaterniond local = it == f.bones.end() ? Eigen::Quaterniond::Identity() : it->second;
      world[b] = (bones[b].parent >= 0 ? world[bones[b].parent] : Eigen::Quaterniond::Identity()) * local;
      if (it == f.bones.end()) continue;
      ++received;
      const Eigen::Vector3d dir = world[b] * to_unity(bones[b].direction);
      const double err = degrees_between(dir, to_unity(expect[b]));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1.0) << bones[b].name << " frame " << k;
      moved = std::max(moved, degrees_between(dir, to_unity(bones[b].direction)));
    }
    EXPECT_EQ(received, int(f.bones.size()));
    EXPECT_GE(received, 20);  // body and arms at least (the model has no fingers)
    EXPECT_NEAR(f.positions.at("Hips").y(), rig.hip_height() * 0.01, 0.05);
  }
  EXPECT_GT(moved, 5.0);  // the pose is not the T-pose: the comparison can fail
  std::printf("VMC: %zu frames, worst bone direction error %.4f degrees\n", got.size(), worst);
}

TEST(GenerateTo, WritesTheClipOnTheTargetSkeleton) {
  const auto& d = clip_dir();
  const std::string m = (d / "m.safetensors").string(), wav = (d / "a.wav").string();
  const std::string mix = std::string(TG_TEST_DATA) + "/mixamo_zyx.bvh";
  const CliRun plain = run_cli("generate --model '" + m + "' --audio '" + wav + "' --out '" + (d / "p.bvh").string() + "'");
  ASSERT_EQ(plain.status, 0) << plain.err;
  const CliRun to = run_cli("generate --model '" + m + "' --audio '" + wav + "' --to '" + mix + "' --out '" +
                            (d / "t.bvh").string() + "'");
  ASSERT_EQ(to.status, 0) << to.err;
  const Motion p = read_bvh(d / "p.bvh"), t = read_bvh(d / "t.bvh"), target = read_bvh(mix);
  ASSERT_EQ(t.skeleton.joints.size(), target.skeleton.joints.size());
  EXPECT_EQ(t.num_frames, p.num_frames);
  const Motion expect = retarget_motion(p, builtin_humanoid_map(p.skeleton), target, builtin_humanoid_map(target.skeleton));
  ASSERT_EQ(expect.values.size(), t.values.size());
  for (size_t i = 0; i < t.values.size(); ++i) EXPECT_NEAR(t.values[i], expect.values[i], 1e-4) << i;
  const CliRun folder = run_cli("generate --model '" + m + "' --audio '" + d.string() + "' --to '" + mix + "' --out '" +
                                (d / "out").string() + "'");
  EXPECT_EQ(folder.status, 2) << folder.err;
  EXPECT_NE(folder.err.find("--to"), std::string::npos) << folder.err;
}
