// The GENEA layout scan and `prepare` on a tiny synthetic corpus.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "data/dataset.hpp"
#include "data/synth.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("tg_dataset", name); }

// A tiny corpus shared by the tests: 3 trn, 1 val, 1 tst takes of 6 s.
const fs::path& corpus() {
  static const fs::path dir = [] {
    fs::path d = fresh_dir("corpus");
    SynthConfig c;
    c.trn_takes = 3;
    c.val_takes = 1;
    c.tst_takes = 1;
    c.take_minutes = 0.1;
    c.seed = 7;
    write_synth_corpus(d, c);
    return d;
  }();
  return dir;
}

PrepareConfig quiet_config(const fs::path& data, const fs::path& out) {
  PrepareConfig p;
  p.data = data;
  p.out = out;
  p.progress = false;
  return p;
}

void copy_corpus(const fs::path& to) { fs::copy(corpus(), to, fs::copy_options::recursive); }

}  // namespace

TEST(Layout, PairsTakesByStem) {
  const DatasetLayout l = scan_dataset(corpus());
  int trn = 0, val = 0, tst = 0;
  for (const auto& t : l.takes) {
    (t.split == "trn" ? trn : t.split == "val" ? val : tst)++;
    EXPECT_EQ(t.wav.stem(), t.name);
    if (t.split != "tst") EXPECT_EQ(t.bvh.stem(), t.name);
    else EXPECT_TRUE(t.bvh.empty());
  }
  EXPECT_EQ(trn, 3);
  EXPECT_EQ(val, 1);
  EXPECT_EQ(tst, 1);
  EXPECT_TRUE(l.problems.empty());
}

TEST(Layout, ReportsUnpairedFilesAndBrokenLayouts) {
  const fs::path d = fresh_dir("unpaired");
  copy_corpus(d / "c");
  fs::remove(d / "c/trn/bvh/trn_2022_v1_001.bvh");
  fs::copy_file(d / "c/val/bvh/val_2022_v1_000.bvh", d / "c/val/bvh/val_2022_v1_999.bvh");
  const DatasetLayout l = scan_dataset(d / "c");
  ASSERT_EQ(l.problems.size(), 2u);
  EXPECT_NE(l.problems[0].find("trn_2022_v1_001.wav"), std::string::npos);
  EXPECT_NE(l.problems[1].find("val_2022_v1_999.bvh"), std::string::npos);
  EXPECT_EQ(l.takes.size(), 4u);

  EXPECT_THROW(scan_dataset(d / "nope"), Error);
  fs::remove_all(d / "c/trn/bvh");
  try {
    scan_dataset(d / "c");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trn/bvh"), std::string::npos);
  }
}

TEST(Prepare, WritesShapesAndTrainingStatistics) {
  const fs::path out = fresh_dir("cache1");
  const PrepareReport r = prepare_dataset(quiet_config(corpus(), out));
  EXPECT_EQ(r.computed, 5);
  EXPECT_EQ(r.skipped, 0);
  const DatasetCache c = read_cache(out);
  ASSERT_EQ(c.joints.size(), 18u);
  EXPECT_EQ(c.joints.front(), "b_spine0");
  EXPECT_EQ(c.output_dim(), 54);
  EXPECT_EQ(c.input_dim(), 13);
  EXPECT_EQ(c.split("trn").size(), 3u);
  // Normalised trn data lies in [-1, 1] and reaches ±1 in every dimension.
  std::vector<double> reach(54, 0.0);
  for (const CacheTake* t : c.split("trn")) {
    const TakeArrays a = load_take(c, *t);
    EXPECT_NEAR(a.frames, 6 * 30, 2);
    ASSERT_EQ(a.motion.size(), static_cast<size_t>(a.frames * 54));
    FrameMatrix y(a.frames, 54);
    for (int64_t i = 0; i < y.size(); ++i) y.data()[i] = a.motion[i];
    const FrameMatrix z = c.output_stats.normalize(y);
    EXPECT_LE(z.cwiseAbs().maxCoeff(), 1.0 + 1e-6);
    for (int d = 0; d < 54; ++d) reach[d] = std::max(reach[d], z.col(d).cwiseAbs().maxCoeff());
    // The statistics invert exactly (to float precision of the stored features).
    EXPECT_LT((c.output_stats.denormalize(z) - y).cwiseAbs().maxCoeff(), 1e-9);
  }
  for (int d = 0; d < 54; ++d)
    if (c.output_stats.scale[d] > kMinNormScale) {
      EXPECT_NEAR(reach[d], 1.0, 1e-6) << "dimension " << d;
    }
  // Standardised MFCCs of trn have mean 0 and deviation 1.
  double sum = 0, sq = 0;
  int64_t n = 0;
  for (const CacheTake* t : c.split("trn")) {
    const TakeArrays a = load_take(c, *t);
    for (int64_t f = 0; f < a.frames; ++f) {
      const double v = (a.mfcc[f * 13 + 2] - c.input_mean[2]) / c.input_std[2];
      sum += v;
      sq += v * v;
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 1e-4);
  EXPECT_NEAR(sq / n, 1.0, 1e-3);
  // tst has audio only; the skeleton text parses and holds the template pose.
  ASSERT_EQ(c.split("tst").size(), 1u);
  EXPECT_TRUE(load_take(c, *c.split("tst")[0]).motion.empty());
  const Motion tmpl = parse_bvh(c.skeleton_bvh, "index.json");
  EXPECT_EQ(tmpl.num_frames, 1);
  EXPECT_EQ(tmpl.skeleton.joints.size(), read_bvh(corpus() / "trn/bvh/trn_2022_v1_000.bvh").skeleton.joints.size());
  // The capture rate of the first trn take; an index from before it was recorded reads as the
  // feature rate, a bad one is an error naming the field.
  EXPECT_NEAR(c.source_fps, read_bvh(corpus() / "trn/bvh/trn_2022_v1_000.bvh").FrameRate(), 1e-9);
  nlohmann::json j = nlohmann::json::parse(read_file(out / "index.json"));
  j["fps"] = 25.0;  // (the takes are not read again)
  j.erase("source_fps");
  write_file_atomic(out / "index.json", j.dump());
  EXPECT_EQ(read_cache(out).source_fps, 25.0);
  j["source_fps"] = -1;
  write_file_atomic(out / "index.json", j.dump());
  try {
    read_cache(out);
    ADD_FAILURE() << "negative source_fps accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("source_fps"), std::string::npos) << e.what();
  }
}

TEST(Prepare, RerunReusesUnchangedTakes) {
  const fs::path d = fresh_dir("rerun");
  copy_corpus(d / "c");
  const PrepareConfig cfg = quiet_config(d / "c", d / "cache");
  EXPECT_EQ(prepare_dataset(cfg).computed, 5);
  const std::string index1 = read_file(d / "cache/index.json");
  const PrepareReport again = prepare_dataset(cfg);
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.reused, 5);
  EXPECT_EQ(read_file(d / "cache/index.json"), index1);
  // Touching one input recomputes that take only.
  const fs::path wav = d / "c/val/wav/val_2022_v1_000.wav";
  fs::last_write_time(wav, fs::last_write_time(wav) + std::chrono::seconds(5));
  const PrepareReport third = prepare_dataset(cfg);
  EXPECT_EQ(third.computed, 1);
  EXPECT_EQ(third.reused, 4);
}

TEST(Prepare, CorruptTakeIsReportedByNameAndSkipped) {
  const fs::path d = fresh_dir("corrupt");
  copy_corpus(d / "c");
  write_file_atomic(d / "c/trn/wav/trn_2022_v1_002.wav", std::string("RIFF garbage, not a wave file"));
  write_file_atomic(d / "c/val/bvh/val_2022_v1_000.bvh", std::string("HIERARCHY\nROOT x\n{\n"));
  const PrepareReport r = prepare_dataset(quiet_config(d / "c", d / "cache"));
  EXPECT_EQ(r.skipped, 2);
  EXPECT_EQ(r.computed, 3);
  int named = 0;
  for (const auto& p : r.problems)
    named += p.find("trn_2022_v1_002") != std::string::npos || p.find("val_2022_v1_000") != std::string::npos;
  EXPECT_EQ(named, 2);
  EXPECT_EQ(read_cache(d / "cache").takes.size(), 3u);
}

TEST(Prepare, RejectsBadSettingsAndMissingCache) {
  PrepareConfig cfg = quiet_config(corpus(), fresh_dir("bad"));
  cfg.joints = "b_head_typo";
  EXPECT_THROW(prepare_dataset(cfg), Error);
  cfg.joints = "upper-body";
  cfg.fps = -1;
  EXPECT_THROW(prepare_dataset(cfg), Error);
  EXPECT_THROW(read_cache(fresh_dir("empty")), Error);
}
