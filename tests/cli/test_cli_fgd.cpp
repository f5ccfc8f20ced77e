// `fgd train`, `fgd distance` and `evaluate --fgd --baselines` end to end on a tiny synthetic
// corpus, and their errors (exit 1 runtime, 2 usage).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_run.hpp"
#include "support/temp_dir.hpp"
#include "eval/frechet.hpp"
#include "util/npy.hpp"

namespace fs = std::filesystem;
using namespace transgesture::test;

namespace {

const fs::path& dir() {
  static const fs::path d = fresh_dir("tg_cli_fgd", "work");
  return d;
}

CliRun cli(const std::string& args) { return run_cli(args, dir()); }

}  // namespace

TEST(CliFgd, TrainEvaluateAndDistance) {
  ASSERT_EQ(cli("synth --out corpus --seed 4 --trn 2 --val 2 --tst 0 --minutes 0.5").status, 0);
  const CliRun t = cli("fgd train --data corpus --out fgd.safetensors --epochs 2 --batch 16 --quiet");
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_NE(t.out.find("FGD extractor fnv1a64:"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("trained on corpus (2 clips"), std::string::npos) << t.out;
  const CliRun e = cli("evaluate --pred corpus/val/bvh --gt corpus/val/bvh --fgd fgd.safetensors --baselines --json ev.json");
  ASSERT_EQ(e.status, 0) << e.err;
  EXPECT_NE(e.out.find("mismatched gt"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("fnv1a64:"), std::string::npos) << "every report names its extractor";
  const nlohmann::json j = nlohmann::json::parse(slurp(dir() / "ev.json"));
  const auto& rows = j["field"]["rows"];
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[1]["name"], "model");
  EXPECT_NEAR(rows[1]["fgd"].get<double>(), 0.0, 1e-6);  // pred == gt
  EXPECT_GT(rows[2]["fgd"].get<double>(), rows[0]["fgd"].get<double>());  // mean pose > other half
  EXPECT_EQ(rows[2]["beat_consistency"].get<double>(), 0.0);              // a frozen pose has no beats
  EXPECT_GT(rows[1]["beat_consistency"].get<double>(), 0.0);              // audio found in corpus/val/wav
  EXPECT_EQ(j["field"]["extractor"]["checksum"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  // train --fgd: the val FGD of every epoch, naming the extractor.
  ASSERT_EQ(cli("prepare --data corpus --out cache").status, 0);
  const CliRun tr = cli("train --data cache --out run --epochs 2 --hidden 16 --chunk 64 --quiet --fgd fgd.safetensors");
  ASSERT_EQ(tr.status, 0) << tr.err;
  EXPECT_NE(tr.err.find("epoch 1: val FGD"), std::string::npos) << tr.err;
  EXPECT_NE(tr.err.find("epoch 2: val FGD"), std::string::npos) << tr.err;
  EXPECT_NE(tr.err.find(j["field"]["extractor"]["checksum"].get<std::string>()), std::string::npos) << tr.err;
  // fgd distance: the same number as the library's Fréchet distance.
  const double a[6] = {0, 1, 2, 3, 4, 6}, b[6] = {1, 0, 3, 3, 5, 9};
  transgesture::write_npy(dir() / "a.npy", a, 3, 2);
  transgesture::write_npy(dir() / "b.npy", b, 3, 2);
  const CliRun d = cli("fgd distance a.npy b.npy");
  ASSERT_EQ(d.status, 0) << d.err;
  transgesture::FrameMatrix ma(3, 2), mb(3, 2);
  ma << 0, 1, 2, 3, 4, 6;
  mb << 1, 0, 3, 3, 5, 9;
  EXPECT_NEAR(std::stod(d.out), transgesture::frechet_distance(ma, mb), 1e-5);
}

TEST(CliFgd, Errors) {
  EXPECT_EQ(cli("fgd train --data nowhere --out x.safetensors --window 45").status, 2);
  const CliRun missing = cli("fgd train --data nowhere --out x.safetensors --quiet");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("nowhere"), std::string::npos) << missing.err;
  EXPECT_EQ(cli("fgd distance only_one.npy").status, 2);
  const double a[2] = {1, 2};
  transgesture::write_npy(dir() / "one.npy", a, 1, 2);
  EXPECT_EQ(cli("fgd distance one.npy one.npy").status, 1);  // one sample: no covariance
  const std::string walk = std::string(TG_TEST_DATA) + "/walk_120fps.bvh";
  const CliRun bad = cli("evaluate --pred " + walk + " --gt " + walk + " --joints all --fgd missing.safetensors");
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("missing.safetensors"), std::string::npos) << bad.err;
}
