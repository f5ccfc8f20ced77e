// End to end with fingers and the measures: synth -> prepare (upper-body-fingers)
// -> train (--min-speech) -> generate -> evaluate (--speech) -> render, through the CLI.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string("'") + TG_CLI_PATH + "' " + args + " >>'" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(CliFingers, TrainGenerateEvaluateRenderWithFingers) {
  const fs::path d = transgesture::test::scratch_root("tg_fingers");
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path log = d / "log";
  const std::string D = d.string();
  ASSERT_EQ(run("synth --out " + D + "/corpus --trn 2 --val 1 --tst 0 --minutes 0.3 --listening 1 --quiet", log), 0) << read_file(log);
  ASSERT_EQ(run("prepare --data " + D + "/corpus --out " + D + "/cache --joints upper-body-fingers", log), 0) << read_file(log);
  ASSERT_EQ(run("train --data " + D + "/cache --out " + D + "/run --epochs 1 --hidden 16 --chunk 64 --stride 32 "
                "--min-speech 0.3 --quiet", log), 0) << read_file(log);
  EXPECT_NE(read_file(log).find("chunks have at least 30% speech frames"), std::string::npos) << read_file(log);
  ASSERT_EQ(run("generate --model " + D + "/run/model.safetensors --audio " + D + "/corpus/val/wav --out " + D + "/gen", log), 0)
      << read_file(log);
  const Motion g = read_bvh(d / "gen/val_2022_v1_000.bvh");
  // The model drives the finger joints: their channels change over time.
  const Joint& finger = g.skeleton.joints[g.skeleton.Require("b_r_index2")];
  double lo = 1e9, hi = -1e9;
  for (int f = 0; f < g.num_frames; ++f)
    for (size_t c = 0; c < finger.channels.size(); ++c)
      if (is_rotation(finger.channels[c])) lo = std::min(lo, g.Frame(f)[finger.first_channel + c]), hi = std::max(hi, g.Frame(f)[finger.first_channel + c]);
  EXPECT_GT(hi - lo, 1e-3) << "finger channels are predicted, not the template";
  ASSERT_EQ(run("evaluate --pred " + D + "/gen --gt " + D + "/corpus/val/bvh --joints upper-body-fingers --speech " + D +
                "/corpus/val --json " + D + "/ev.json", log), 0) << read_file(log);
  const nlohmann::json ev = nlohmann::json::parse(read_file(d / "ev.json"));
  const auto& s = ev["overall"]["symmetry"];
  EXPECT_GT(s["speech_frames"].get<int>(), 0);
  EXPECT_GT(s["silence_frames"].get<int>(), 0);
  EXPECT_TRUE(s["gt"]["active_speech"].is_number());
  EXPECT_GT(s["gt"]["active_speech"].get<double>(), s["gt"]["active_silence"].get<double>()) << "gt gestures while speaking";
  EXPECT_NE(read_file(log).find("L-R speed corr"), std::string::npos);
  ASSERT_EQ(run("render --bvh " + D + "/gen/val_2022_v1_000.bvh --out " + D + "/sheet.png", log), 0) << read_file(log);
  // A cache without speech activity: --min-speech asks to re-run prepare.
  nlohmann::json idx = nlohmann::json::parse(read_file(d / "cache/index.json"));
  for (auto& t : idx["takes"]) t.erase("speech");
  write_file_atomic(d / "cache/index.json", idx.dump());
  fs::remove(log);
  EXPECT_EQ(run("train --data " + D + "/cache --out " + D + "/run2 --epochs 1 --hidden 8 --chunk 64 --min-speech 0.3 --quiet", log), 1);
  EXPECT_NE(read_file(log).find("re-run prepare"), std::string::npos) << read_file(log);
  fs::remove_all(d);
}
