// BEAT, ZEGGS and flat (Trinity) layouts on small trees built here from synthetic takes:
// detection, pairing, the split (file or seeded fraction, written into the cache) and the
// takes that are reported and skipped.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "data/dataset.hpp"
#include "data/layouts.hpp"
#include "data/synth.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("tg_layouts", name); }

// Six 3-second GENEA-skeleton takes: the material every tree is built from.
const fs::path& takes() {
  static const fs::path dir = [] {
    fs::path d = fresh_dir("src");
    SynthConfig c;
    c.trn_takes = 6;
    c.val_takes = c.tst_takes = 0;
    c.take_minutes = 0.05;
    c.seed = 5;
    write_synth_corpus(d, c);
    return d;
  }();
  return dir;
}

// Copies synthetic take `i` to DIR/<rel>.wav and .bvh.
void put(const fs::path& dir, int i, const std::string& rel, bool wav = true, bool bvh = true) {
  const std::string name = synth_take_name("trn", i);
  fs::create_directories((dir / rel).parent_path());
  if (wav) fs::copy_file(takes() / "trn/wav" / (name + ".wav"), dir / (rel + ".wav"));
  if (bvh) fs::copy_file(takes() / "trn/bvh" / (name + ".bvh"), dir / (rel + ".bvh"));
}

std::map<std::string, std::string> split_of(const DatasetLayout& l) {
  std::map<std::string, std::string> m;
  for (const DatasetTake& t : l.takes) m[t.name] = t.split;
  return m;
}

bool mentions(const std::vector<std::string>& lines, const std::string& what) {
  for (const auto& l : lines)
    if (l.find(what) != std::string::npos) return true;
  return false;
}

std::string error_of(const fs::path& dir, const LayoutOptions& o) {
  try {
    scan_layout(dir, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

PrepareConfig quiet(const fs::path& data, const fs::path& out) {
  PrepareConfig p;
  p.data = data;
  p.out = out;
  p.progress = false;
  return p;
}

}  // namespace

TEST(Layouts, BeatSpeakerFoldersWithAnnotations) {
  const fs::path d = fresh_dir("beat");
  put(d, 0, "1/1_wayne_0_1_1");
  put(d, 1, "1/1_wayne_0_2_2");
  put(d, 2, "1/1_wayne_1_3_3");
  put(d, 3, "2/2_scott_0_1_1");
  put(d, 4, "2/2_scott_0_2_2");
  put(d, 5, "2/2_scott_0_9_9", true, false);  // audio without motion
  fs::remove_all(d / "../beat_speaker2");
  for (const char* a : {"1/1_wayne_0_1_1.json", "1/1_wayne_0_1_1.TextGrid", "2/2_scott_0_1_1.txt", "2/2_scott_0_1_1.csv"})
    write_file_atomic(d / a, std::string("annotation"));
  // Speaker 2 lives elsewhere, linked in (as datasets on shared disks often are).
  fs::rename(d / "2", d / "../beat_speaker2");
  fs::create_directory_symlink(fs::absolute(d / "../beat_speaker2"), d / "2");
  LayoutOptions o;
  o.val_fraction = 0.4;
  o.seed = 11;
  const LayoutScan s = scan_layout(d, o);
  EXPECT_EQ(s.name, "beat");
  EXPECT_NE(s.detection.find("detected beat: 2 speaker folder"), std::string::npos) << s.detection;
  ASSERT_EQ(s.layout.takes.size(), 5u);
  ASSERT_EQ(s.layout.problems.size(), 1u);  // annotations are not reported, the lone WAV is
  EXPECT_NE(s.layout.problems[0].find("2_scott_0_9_9.wav"), std::string::npos);
  // round(0.4 * 5) = 2 validation takes, one per speaker (the draw is stratified).
  std::set<char> val_speakers;
  for (const DatasetTake& t : s.layout.takes) {
    EXPECT_EQ(t.wav.stem(), t.name);
    EXPECT_EQ(t.bvh.stem(), t.name);
    if (t.split == "val") val_speakers.insert(t.name[0]);
  }
  EXPECT_EQ(val_speakers, (std::set<char>{'1', '2'}));
  // The same seed draws the same split; the split is reported in JSON for the cache.
  EXPECT_EQ(split_of(scan_layout(d, o).layout), split_of(s.layout));
  EXPECT_EQ(s.split["method"], "val-fraction");
  EXPECT_EQ(s.split["seed"], 11);
}

TEST(Layouts, ZeggsAndTrinityFlatFolders) {
  const fs::path z = fresh_dir("zeggs");
  put(z, 0, "001_Neutral_0_x_1_0");
  put(z, 1, "002_Neutral_1_x_1_0");
  put(z, 2, "015_Sad_0_x_1_0");
  put(z, 3, "016_Sad_1_x_1_0");
  const LayoutScan s = scan_layout(z, {});
  EXPECT_EQ(s.name, "zeggs");
  EXPECT_NE(s.detection.find("NNN_Style"), std::string::npos) << s.detection;
  // The default fraction 0.1 of 4 takes still holds out one take.
  int val = 0;
  for (const DatasetTake& t : s.layout.takes) val += t.split == "val";
  EXPECT_EQ(val, 1);
  EXPECT_EQ(s.split["val_fraction"], 0.1);

  const fs::path t = fresh_dir("trinity");
  for (int i = 0; i < 3; ++i) put(t, i, "Recording_00" + std::to_string(i + 1));
  const LayoutScan f = scan_layout(t, {});
  EXPECT_EQ(f.name, "flat");
  EXPECT_EQ(f.layout.takes.size(), 3u);
  // Trinity as released: Audio/ and Motion/ folders, paired by name across them.
  const fs::path am = fresh_dir("trinity_am");
  for (int i = 0; i < 3; ++i) {
    put(am, i, "Audio/Recording_00" + std::to_string(i + 1), true, false);
    put(am, i, "Motion/Recording_00" + std::to_string(i + 1), false, true);
  }
  const LayoutScan g = scan_layout(am, {});
  EXPECT_EQ(g.name, "flat");
  ASSERT_EQ(g.layout.takes.size(), 3u);
  EXPECT_EQ(g.layout.takes[0].wav.parent_path().filename(), "Audio");
  EXPECT_EQ(g.layout.takes[0].bvh.parent_path().filename(), "Motion");
  // A layout given by name is used as given.
  LayoutOptions o;
  o.layout = "flat";
  EXPECT_EQ(scan_layout(z, o).name, "flat");
}

TEST(Layouts, SplitFileAndItsErrors) {
  const fs::path d = fresh_dir("splitfile");
  for (int i = 0; i < 4; ++i) put(d, i, "Recording_00" + std::to_string(i + 1));
  LayoutOptions o;
  o.split_file = d / "split.csv";
  write_file_atomic(o.split_file, std::string("\xEF\xBB\xBFstem,set\r\nRecording_001,trn\nRecording_002, train\n# note\n\n"
                                              "Recording_003,validation\nRecording_009,trn\n"));
  const LayoutScan s = scan_layout(d, o);
  EXPECT_EQ(split_of(s.layout), (std::map<std::string, std::string>{
                                    {"Recording_001", "trn"}, {"Recording_002", "trn"}, {"Recording_003", "val"}}));
  EXPECT_TRUE(mentions(s.layout.problems, "Recording_004: not in"));        // left out, said so
  EXPECT_TRUE(mentions(s.layout.problems, "'Recording_009' has no WAV"));  // listed, not found
  EXPECT_EQ(s.split["method"], "split-file");
  // A test take keeps its audio only.
  write_file_atomic(o.split_file, std::string("Recording_001,trn\nRecording_002,test\n"));
  for (const DatasetTake& t : scan_layout(d, o).layout.takes) {
    if (t.name == "Recording_002") {
      EXPECT_TRUE(t.bvh.empty());
    }
  }
  // Malformed files name the line.
  const std::map<std::string, std::string> bad = {
      {"Recording_001,trn,extra\n", "split.csv:1: expected 'stem,set'"},
      {"Recording_001,trn\nRecording_002,holdout\n", "split.csv:2: set 'holdout' is not"},
      {"Recording_001,trn\nRecording_001,val\n", "split.csv:2: take 'Recording_001' listed twice"},
      {"Recording_001\n", "split.csv:1: expected 'stem,set'"},
      {"# empty\n", "lists no take"},
      {"Recording_001,val\n", "no training take"},
  };
  for (const auto& [text, want] : bad) {
    write_file_atomic(o.split_file, text);
    const std::string e = error_of(d, o);
    EXPECT_NE(e.find(want), std::string::npos) << text << " -> " << e;
  }
  o.split_file = d / "missing.csv";
  EXPECT_NE(error_of(d, o).find("missing.csv"), std::string::npos);
  // Bad fractions, unknown layouts, a GENEA folder with a split of its own.
  LayoutOptions f;
  f.val_fraction = 1.0;
  EXPECT_NE(error_of(d, f).find("val_fraction"), std::string::npos);
  LayoutOptions l;
  l.layout = "trinity";
  EXPECT_NE(error_of(d, l).find("not genea, beat, zeggs or flat"), std::string::npos);
  LayoutOptions g;
  g.val_fraction = 0.2;
  EXPECT_NE(error_of(takes(), g).find("has its own split"), std::string::npos);
  EXPECT_NE(error_of(fresh_dir("nothing"), {}).find("no .wav or .bvh"), std::string::npos);
}

TEST(Layouts, PrepareWritesTheSplitAndSkipsBadTakesByName) {
  const fs::path d = fresh_dir("prep");
  for (int i = 0; i < 5; ++i) put(d, i, "00" + std::to_string(i + 1) + "_Happy_0_x_1_0");
  // Take 4: a joint renamed; take 5: unreadable audio.
  Motion m = read_bvh(d / "004_Happy_0_x_1_0.bvh");
  m.skeleton.joints[7].name = "b_renamed";
  write_bvh(d / "004_Happy_0_x_1_0.bvh", m);
  write_file_atomic(d / "005_Happy_0_x_1_0.wav", std::string("RIFF not really"));
  PrepareConfig cfg = quiet(d, fresh_dir("prep_cache"));
  cfg.val_fraction = 0.25;
  cfg.split_seed = 3;
  const PrepareReport r = prepare_dataset(cfg);
  EXPECT_EQ(r.skipped, 2);
  EXPECT_TRUE(mentions(r.info, "detected zeggs"));
  EXPECT_TRUE(mentions(r.info, "GENEA 2022 skeleton"));
  EXPECT_TRUE(mentions(r.problems, "004_Happy_0_x_1_0.bvh: skeleton differs from the first take's"));
  EXPECT_TRUE(mentions(r.problems, "joint 7 is 'b_renamed'"));
  EXPECT_TRUE(mentions(r.problems, "005_Happy_0_x_1_0"));
  const nlohmann::json index = nlohmann::json::parse(read_file(cfg.out / "index.json"));
  EXPECT_EQ(index["layout"], "zeggs");
  EXPECT_EQ(index["split"]["seed"], 3);
  // CACHE/split.csv names every take's set; given back as --split-file it reproduces the split.
  const std::string csv = read_file(cfg.out / "split.csv");
  EXPECT_EQ(csv.rfind("stem,set\n", 0), 0u);
  PrepareConfig again = quiet(d, fresh_dir("prep_cache2"));
  fs::copy_file(cfg.out / "split.csv", d / "../prep_split.csv", fs::copy_options::overwrite_existing);
  again.split_file = d / "../prep_split.csv";
  prepare_dataset(again);
  std::map<std::string, std::string> a, b;
  for (const CacheTake& t : read_cache(cfg.out).takes) a[t.name] = t.split;
  for (const CacheTake& t : read_cache(again.out).takes) b[t.name] = t.split;
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.size(), 3u);
}
