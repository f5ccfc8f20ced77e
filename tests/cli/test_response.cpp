// `response --bvh --segment` on a tiny pulse-voiced corpus: the corpus's own ground truth must
// follow its own audio clearly more than the other pieces' (the measure's ceiling, issue 18),
// and the errors of the new options.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture::test;

namespace {

const fs::path& dir() {
  static const fs::path d = fresh_dir("tg_cli_response", "work");
  return d;
}

CliRun cli(const std::string& args) { return run_cli(args, dir()); }

}  // namespace

TEST(CliResponse, GroundTruthFollowsItsOwnAudio) {
  ASSERT_EQ(cli("synth --out c --seed 7 --trn 1 --val 2 --tst 0 --minutes 0.5 --voices pulse --quiet").status, 0);
  ASSERT_EQ(cli("prepare --data c --out cache").status, 0);
  // Any model file will do: with --bvh only its MFCC settings are used.
  const CliRun t = cli("train --data cache --out run --epochs 1 --max-steps 1 --hidden 8 --chunk 64 --quiet");
  ASSERT_EQ(t.status, 0) << t.err;
  const std::string val = "--audio c/val/wav/val_2022_v1_000.wav c/val/wav/val_2022_v1_001.wav";
  const std::string bvh = " --bvh c/val/bvh/val_2022_v1_000.bvh c/val/bvh/val_2022_v1_001.bvh";
  const CliRun r = cli("response --model run/model.safetensors " + val + bvh + " --segment 5 --json r.json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir() / "r.json"));
  EXPECT_EQ(j["motion"], "ground truth (--bvh)");
  ASSERT_EQ(j["clean"]["clips"].size(), 12u);  // 2 takes of 30 s in 5 s pieces
  EXPECT_EQ(j["clean"]["clips"][1]["clip"], "val_2022_v1_000@1");
  const auto& m = j["clean"]["mean"];
  // The synthetic gestures are driven by the script: own audio well above the chance level.
  EXPECT_GT(m["height_own"].get<double>(), m["height_mismatched"].get<double>() + 0.2) << m;
  EXPECT_GT(m["speed_own"].get<double>(), m["speed_mismatched"].get<double>() + 0.05) << m;

  const CliRun one = cli("response --model run/model.safetensors " + val + " --bvh c/val/bvh/val_2022_v1_000.bvh");
  EXPECT_EQ(one.status, 1);
  EXPECT_NE(one.err.find("one BVH per --audio clip"), std::string::npos) << one.err;
  const CliRun shortseg = cli("response --model run/model.safetensors " + val + " --segment 1");
  EXPECT_EQ(shortseg.status, 2) << shortseg.err;  // usage: pieces shorter than 3 s
}
