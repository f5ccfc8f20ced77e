// FGD extractors: windows as the reference cuts them, training lowers the loss and is
// deterministic, the file round-trips and rejects damage, and FGD orders obvious cases.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "fgd/extractor.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
namespace fgd = transgesture::fgd;
using transgesture::FrameMatrix;

namespace {

// Two "joints" moving on smooth random curves: [frames, 6].
FrameMatrix clip(int frames, uint64_t seed, double amp = 10.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 3.0);
  FrameMatrix p(frames, 6);
  for (int d = 0; d < 6; ++d) {
    const double w = u(rng), ph = u(rng);
    for (int t = 0; t < frames; ++t) p(t, d) = amp * std::sin(w * t / 30.0 + ph) + d;
  }
  return p;
}

fgd::FgdTrainConfig small() {
  fgd::FgdTrainConfig c;
  c.window = 30;
  c.epochs = 3;
  c.batch = 16;
  c.progress = false;
  return c;
}

const std::vector<std::string> kJoints = {"a", "b"};

}  // namespace

TEST(FgdExtractor, WindowsAsTheReference) {
  // range(0, len - window, window / 2): 100 frames -> starts 0, 15, 30, 45, 60; 30 frames -> none.
  const FrameMatrix w = fgd::make_windows({clip(100, 1), clip(30, 2)}, 30);
  EXPECT_EQ(w.rows(), 5);
  EXPECT_EQ(w.cols(), 30 * 6);
  const FrameMatrix c = clip(100, 1);
  EXPECT_EQ(w(1, 0), c(15, 0));
  EXPECT_EQ(w(1, 6 * 2 + 3), c(17, 3));  // frame 2 of the window, dim 3
  const std::vector<double> mean(6, 1.0), sd(6, 2.0);
  EXPECT_DOUBLE_EQ(fgd::make_windows({c}, 30, &mean, &sd)(0, 4), (c(0, 4) - 1.0) / 2.0);
}

TEST(FgdExtractor, TrainsDeterministicallyAndRoundTrips) {
  std::vector<FrameMatrix> clips;
  for (int i = 0; i < 4; ++i) clips.push_back(clip(400, 10 + i));
  fgd::FgdTrainConfig one = small();
  one.epochs = 1;
  const fgd::FgdExtractor e1 = fgd::train_extractor(clips, kJoints, one, {{"source", "test"}, {"clips", 4}});
  fgd::FgdExtractor e = fgd::train_extractor(clips, kJoints, small(), {{"source", "test"}, {"clips", 4}});
  EXPECT_LT(e.training["final_loss"].get<double>(), e1.training["final_loss"].get<double>());
  EXPECT_EQ(fgd::train_extractor(clips, kJoints, small(), {{"source", "test"}}).params, e.params);
  const fs::path dir = transgesture::test::scratch_root("tg_fgd");
  fs::create_directories(dir);
  const fs::path f = dir / "fgd.safetensors";
  fgd::save_extractor(f, e);
  EXPECT_EQ(e.checksum.rfind("fnv1a64:", 0), 0u);
  const fgd::FgdExtractor back = fgd::load_extractor(f);
  EXPECT_EQ(back.params, e.params);
  EXPECT_EQ(back.buffers, e.buffers);
  EXPECT_EQ(back.mean, e.mean);
  EXPECT_EQ(back.checksum, e.checksum);
  EXPECT_EQ(back.joints, kJoints);
  EXPECT_NE(back.describe().find(e.checksum), std::string::npos);
  EXPECT_NE(back.describe().find("test (4 clips"), std::string::npos) << back.describe();
  // A flipped byte in the weights is an error, not a different FGD.
  std::string bytes = transgesture::read_file(f);
  bytes[bytes.size() - 100] ^= 0x10;
  transgesture::write_file_atomic(dir / "bad.safetensors", bytes);
  EXPECT_THROW(fgd::load_extractor(dir / "bad.safetensors"), transgesture::Error);
  transgesture::write_file_atomic(dir / "junk.safetensors", "not a file");
  EXPECT_THROW(fgd::load_extractor(dir / "junk.safetensors"), transgesture::Error);
  // FGD: the same motion 0, noisy motion closer than a frozen pose.
  std::vector<FrameMatrix> noisy, frozen;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd(0, 0.5);
  for (const FrameMatrix& c : clips) {
    FrameMatrix n = c;
    for (Eigen::Index i = 0; i < n.size(); ++i) n.data()[i] += nd(rng);
    noisy.push_back(n);
    frozen.push_back(c.colwise().mean().replicate(c.rows(), 1));
  }
  EXPECT_NEAR(fgd::fgd_between(back, clips, clips).feature, 0.0, 1e-6);
  const fgd::FgdResult rn = fgd::fgd_between(back, clips, noisy), rf = fgd::fgd_between(back, clips, frozen);
  EXPECT_LT(rn.feature, rf.feature);
  EXPECT_LT(rn.raw, rf.raw);
  EXPECT_EQ(rn.windows_gt, rn.windows_pred);
  fs::remove_all(dir);
}

TEST(FgdExtractor, RejectsTooLittleDataAndBadSettings) {
  EXPECT_THROW(fgd::train_extractor({clip(100, 1)}, kJoints, small(), {}), transgesture::Error);  // 5 windows < batch
  fgd::FgdTrainConfig c = small();
  c.window = 10;
  EXPECT_THROW(c.Validate(), transgesture::Error);
  c = small();
  c.batch = 1;
  EXPECT_THROW(c.Validate(), transgesture::Error);
}
