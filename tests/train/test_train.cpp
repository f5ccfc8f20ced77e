// Training: chunking, shuffling, the loop's run files, bit-exact resume (also after SIGKILL of
// the CLI), config checks on resume, NaN stop, determinism and learning on a synthetic corpus.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <thread>

#include "data/dataset.hpp"
#include "data/synth.hpp"
#include "model/model_file.hpp"
#include "model/safetensors.hpp"
#include "train/train.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("tg_train", name); }

fs::path make_cache(const std::string& name, int trn, int val, double minutes) {
  const fs::path d = fresh_dir(name);
  SynthConfig s;
  s.trn_takes = trn;
  s.val_takes = val;
  s.tst_takes = 0;
  s.take_minutes = minutes;
  s.seed = 11;
  write_synth_corpus(d / "corpus", s);
  PrepareConfig p;
  p.data = d / "corpus";
  p.out = d / "cache";
  p.progress = false;
  prepare_dataset(p);
  return d / "cache";
}

// 3 trn + 1 val takes of 30 s (900 frames at 30 fps).
const fs::path& cache() {
  static const fs::path c = make_cache("c", 3, 1, 0.5);
  return c;
}
// 2 trn takes of 12 s, no val split.
const fs::path& cache_no_val() {
  static const fs::path c = make_cache("c0", 2, 0, 0.2);
  return c;
}

TrainConfig small(const fs::path& data, const fs::path& out) {
  TrainConfig c;
  c.data = data;
  c.out = out;
  c.epochs = 2;
  c.batch = 8;
  c.chunk = 64;
  c.hidden = 16;
  c.seed = 5;
  c.threads = 2;
  c.progress = false;
  return c;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// Everything of a checkpoint that is state (not the config's epochs/max_steps or timings).
void expect_same_state(const fs::path& a, const fs::path& b) {
  const SafeTensors x = read_safetensors(a), y = read_safetensors(b);
  ASSERT_EQ(x.tensors.size(), y.tensors.size());
  for (const auto& [name, t] : x.tensors) {
    ASSERT_TRUE(y.has(name)) << name;
    EXPECT_TRUE(t == y.get(name)) << "tensor " << name << " differs";
  }
  for (const char* k : {"rng", "adam_step", "epoch", "step_in_epoch", "global_step", "best"})
    EXPECT_EQ(x.metadata_at(k), y.metadata_at(k)) << k;
}

void expect_same_metrics(const std::vector<MetricsRow>& a, const std::vector<MetricsRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].epoch, b[i].epoch);
    EXPECT_EQ(a[i].step, b[i].step);
    EXPECT_EQ(a[i].train.total, b[i].train.total) << "row " << i;
    EXPECT_EQ(a[i].train.mse, b[i].train.mse);
    EXPECT_EQ(a[i].train.var, b[i].train.var);
    ASSERT_EQ(a[i].val.has_value(), b[i].val.has_value());
    if (a[i].val) {
      EXPECT_EQ(a[i].val->total, b[i].val->total);
    }
  }
}

// metrics.csv without its last column (frames/s is wall-clock).
std::string csv_without_rate(const fs::path& p) {
  std::string s = read_file(p), out;
  size_t pos = 0;
  while (pos < s.size()) {
    const size_t e = s.find('\n', pos);
    const std::string line = s.substr(pos, e - pos);
    out += line.substr(0, line.rfind(',')) + "\n";
    pos = e + 1;
  }
  return out;
}

}  // namespace

TEST(TrainConfig, ValidateNamesTheField) {
  TrainConfig ok = small("cache", "run");
  EXPECT_NO_THROW(ok.Validate());
  auto field = [&](auto change) {
    TrainConfig c = ok;
    change(c);
    return error_of([&] { c.Validate(); });
  };
  EXPECT_NE(field([](TrainConfig& c) { c.batch = 0; }).find("TrainConfig.batch"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.chunk = 1; }).find("TrainConfig.chunk"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.stride = -1; }).find("TrainConfig.stride"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.lr = NAN; }).find("TrainConfig.lr"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.epochs = 0; }).find("TrainConfig.epochs"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.data.clear(); }).find("TrainConfig.data"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.loss.var = -1; }).find("TrainConfig.loss"), std::string::npos);
  EXPECT_NE(field([](TrainConfig& c) { c.max_steps = -3; }).find("TrainConfig.max_steps"), std::string::npos);
  // Defaults as documented; stride 0 means "= chunk".
  TrainConfig d;
  EXPECT_EQ(d.epochs, 10);
  EXPECT_EQ(d.batch, 32);
  EXPECT_EQ(d.effective_stride(), 256);
  EXPECT_EQ(d.loss.mean, 2.0);
  // JSON round trip.
  ok.feedback = Feedback::scheduled;
  ok.lr = 3e-4;
  const TrainConfig back = train_config_from_json(to_json(ok));
  EXPECT_EQ(to_json(back), to_json(ok));
}

TEST(TrainData, ChunksAreStandardisedWindowsWithStride) {
  const DatasetCache c = read_cache(cache());
  std::vector<std::string> notes;
  const int chunk = 64, stride = 50;
  const ChunkSet cs = make_chunks(c, "trn", chunk, stride, notes);
  EXPECT_TRUE(notes.empty());
  size_t expected = 0;
  for (const CacheTake* t : c.split("trn")) expected += size_t((t->frames - chunk) / stride + 1);
  ASSERT_EQ(cs.size(), expected);
  // The 3rd chunk of the 2nd take, checked against the raw cache arrays.
  const CacheTake* take = c.split("trn")[1];
  const size_t per_take = size_t((c.split("trn")[0]->frames - chunk) / stride + 1);
  const uint32_t idx = uint32_t(per_take + 2);
  std::vector<float> bx(size_t(chunk) * cs.input_dim), by(size_t(chunk) * cs.output_dim);
  cs.gather(&idx, 1, bx.data(), by.data());
  const TakeArrays raw = load_take(c, *take);
  for (int f = 0; f < chunk; f += 7) {
    const size_t src = size_t(2 * stride + f);
    for (int k = 0; k < cs.input_dim; ++k)
      EXPECT_NEAR(bx[f * cs.input_dim + k], (raw.mfcc[src * cs.input_dim + k] - c.input_mean[k]) / c.input_std[k], 1e-5);
    for (int k = 0; k < cs.output_dim; ++k)
      EXPECT_NEAR(by[f * cs.output_dim + k],
                  (raw.motion[src * cs.output_dim + k] - c.output_stats.mean[k]) / c.output_stats.scale[k], 1e-4);
  }
  // Non-overlapping default: chunk starts are multiples of the chunk within a take.
  const ChunkSet flat = make_chunks(c, "trn", chunk, chunk, notes);
  EXPECT_EQ(flat.starts[1] - flat.starts[0], chunk);
  EXPECT_EQ(flat.size(), size_t(3 * (c.split("trn")[0]->frames / chunk)));
}

TEST(TrainData, ShortTakesAreSkippedAndNoChunkIsAnError) {
  const DatasetCache c = read_cache(cache());
  const int too_long = int(c.split("trn")[0]->frames) + 1;
  std::vector<std::string> notes;
  const ChunkSet cs = make_chunks(c, "trn", too_long, too_long, notes);
  EXPECT_EQ(cs.size(), 0u);
  ASSERT_EQ(notes.size(), 3u);
  EXPECT_NE(notes[0].find(c.split("trn")[0]->name), std::string::npos);
  EXPECT_NE(error_of([&] { load_train_data(c, too_long, too_long); }).find("no training chunk"), std::string::npos);
  const TrainData no_val = load_train_data(read_cache(cache_no_val()), 64, 64);
  EXPECT_EQ(no_val.val.size(), 0u);
  ASSERT_EQ(no_val.notes.size(), 1u);
  EXPECT_NE(no_val.notes[0].find("without validation"), std::string::npos);
}

TEST(TrainData, NonFiniteCacheValuesAreRejectedNamingTheTake) {
  const fs::path copy = fresh_dir("nan_cache") / "cache";
  fs::copy(cache_no_val(), copy, fs::copy_options::recursive);
  const DatasetCache c = read_cache(copy);
  const CacheTake& take = *c.split("trn")[1];
  TakeArrays a = load_take(c, take);
  a.motion[5 * c.output_dim() + 3] = NAN;
  write_npy(c.motion_path(take), a.motion.data(), size_t(a.frames), size_t(c.output_dim()));
  const std::string e = error_of([&] { load_train_data(c, 64, 64); });
  EXPECT_NE(e.find(take.name), std::string::npos) << e;
  EXPECT_NE(e.find("frame 5, column 3 is not finite"), std::string::npos) << e;
}

TEST(TrainData, EpochOrderIsASeededPermutation) {
  const auto a = epoch_order(100, 1, 1);
  std::set<uint32_t> s(a.begin(), a.end());
  EXPECT_EQ(s.size(), 100u);
  EXPECT_EQ(*s.rbegin(), 99u);
  EXPECT_EQ(a, epoch_order(100, 1, 1));
  EXPECT_NE(a, epoch_order(100, 1, 2));
  EXPECT_NE(a, epoch_order(100, 2, 1));
  EXPECT_EQ(batches_per_epoch(17, 8), 3);
  EXPECT_EQ(batches_per_epoch(16, 8), 2);
  EXPECT_EQ(scheduled_probability(0, 5), 1.0);
  EXPECT_EQ(scheduled_probability(2, 5), 0.5);
  EXPECT_EQ(scheduled_probability(4, 5), 0.0);
}

TEST(Train, WritesMetricsCheckpointsAndAUsableModel) {
  const fs::path run = fresh_dir("files");
  TrainConfig c = small(cache(), run);
  const TrainResult r = train_model(c);
  const DatasetCache dc = read_cache(cache());
  const int64_t per_epoch = batches_per_epoch(3 * (dc.split("trn")[0]->frames / 64), 8);
  ASSERT_EQ(r.metrics.size(), 2u);
  EXPECT_EQ(r.steps, 2 * per_epoch);
  EXPECT_TRUE(r.has_val);
  const std::string csv = read_file(run / "metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "epoch,step,loss,mse,vel,mean,var,val_loss,val_mse,val_vel,val_mean,val_var,frames_per_s");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  for (const auto& m : r.metrics) {
    ASSERT_TRUE(m.val);
    // total = mse + lambda-weighted terms
    EXPECT_NEAR(m.val->total, m.val->mse + m.val->vel + 2 * m.val->mean + 5 * m.val->var, 1e-9);
  }
  const ModelBundle m = load_model(run / "model.safetensors");
  EXPECT_EQ(m.config.hidden, 16);
  EXPECT_EQ(m.joints, dc.joints);
  EXPECT_EQ(m.input_mean, dc.input_mean);
  EXPECT_EQ(m.training.at("epochs").get<int>(), 2);
  EXPECT_EQ(m.training.at("feedback").get<std::string>(), "model");
  const SafeTensors last = read_safetensors(run / "checkpoints" / "last.safetensors");
  EXPECT_EQ(last.metadata_at("global_step"), std::to_string(2 * per_epoch));
  EXPECT_TRUE(last.has("adam.m.joint.weight"));
  EXPECT_TRUE(last.has("adam.v.enc.gru.weight_hh_l1"));
  EXPECT_TRUE(fs::exists(run / "checkpoints" / "best.safetensors"));
  // The model file holds the best epoch's weights.
  const SafeTensors best = read_safetensors(run / "checkpoints" / "best.safetensors");
  const SafeTensors model = read_safetensors(run / "model.safetensors");
  EXPECT_TRUE(model.get("joint.weight") == best.get("joint.weight"));
  // Starting over in a used run directory is refused.
  EXPECT_NE(error_of([&] { train_model(c); }).find("--resume"), std::string::npos);
}

TEST(Train, ResumeContinuesBitExactly) {
  const fs::path straight = fresh_dir("straight"), split = fresh_dir("split");
  TrainConfig a = small(cache(), straight);
  const TrainResult ra = train_model(a);
  TrainConfig b = small(cache(), split);
  b.epochs = 1;
  train_model(b);
  b.epochs = 2;
  b.resume = true;
  const TrainResult rb = train_model(b);
  expect_same_state(straight / "checkpoints" / "last.safetensors", split / "checkpoints" / "last.safetensors");
  expect_same_metrics(ra.metrics, rb.metrics);
  EXPECT_EQ(csv_without_rate(straight / "metrics.csv"), csv_without_rate(split / "metrics.csv"));
  // Resuming a finished run trains nothing more.
  const TrainResult again = train_model(b);
  EXPECT_EQ(again.steps, ra.steps);
}

TEST(Train, ScheduledResumeFromAMidEpochStopIsBitExact) {
  const fs::path straight = fresh_dir("sched_straight"), split = fresh_dir("sched_split");
  TrainConfig a = small(cache(), straight);
  a.feedback = Feedback::scheduled;
  const TrainResult ra = train_model(a);
  TrainConfig b = a;
  b.out = split;
  b.max_steps = 3;  // inside epoch 1
  const TrainResult partial = train_model(b);
  EXPECT_EQ(partial.steps, 3);
  EXPECT_EQ(partial.epochs_done, 0);
  b.max_steps = 0;
  b.resume = true;
  const TrainResult rb = train_model(b);
  expect_same_state(straight / "checkpoints" / "last.safetensors", split / "checkpoints" / "last.safetensors");
  expect_same_metrics(ra.metrics, rb.metrics);
}

TEST(Train, KilledCliRunResumesToTheSameModel) {
  const fs::path run = fresh_dir("killed"), ref = fresh_dir("killed_ref");
  const int epochs = 12;
  std::vector<std::string> args = {TG_CLI_PATH, "train", "--data", cache().string(), "--out", run.string(),
                                   "--epochs", std::to_string(epochs), "--batch", "8", "--chunk", "64",
                                   "--hidden", "16", "--seed", "5", "--threads", "2", "--quiet"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execv(TG_CLI_PATH, argv.data());
    _exit(127);
  }
  const fs::path last = run / "checkpoints" / "last.safetensors";
  int status = 0;
  bool exited = false;
  for (int i = 0; i < 60000 && !fs::exists(last); ++i) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_FALSE(exited) << "the CLI ended before writing a checkpoint";
  ASSERT_TRUE(fs::exists(last));
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the CLI finished before it could be killed";
  const int at_kill = std::stoi(read_safetensors(last).metadata_at("epoch"));
  EXPECT_GE(at_kill, 1);
  EXPECT_LT(at_kill, epochs);

  std::string cmd;
  for (const auto& s : args) cmd += "'" + s + "' ";
  ASSERT_EQ(std::system((cmd + "--resume > /dev/null").c_str()), 0);
  TrainConfig c = small(cache(), ref);
  c.epochs = epochs;
  const TrainResult r = train_model(c);
  expect_same_state(ref / "checkpoints" / "last.safetensors", last);
  EXPECT_EQ(csv_without_rate(ref / "metrics.csv"), csv_without_rate(run / "metrics.csv"));
  EXPECT_EQ(r.metrics.size(), size_t(epochs));
}

TEST(Train, ResumeWithDifferentSettingsNamesTheField) {
  const fs::path run = fresh_dir("mismatch");
  TrainConfig c = small(cache(), run);
  c.epochs = 1;
  train_model(c);
  c.epochs = 2;
  c.resume = true;
  auto with = [&](auto change) {
    TrainConfig d = c;
    change(d);
    return error_of([&] { train_model(d); });
  };
  EXPECT_NE(with([](TrainConfig& d) { d.hidden = 8; }).find("hidden was 16"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& d) { d.batch = 4; }).find("batch"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& d) { d.feedback = Feedback::teacher; }).find("feedback"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& d) { d.lr = 1e-2; }).find("lr"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& d) { d.out = fresh_dir("empty_run"); }).find("no checkpoint"), std::string::npos);
}

TEST(Train, NonFiniteLossStopsAndKeepsTheLastGoodCheckpoint) {
  // lr 1e30 with one batch per epoch: epoch 1's loss is finite (computed before the update),
  // the update overflows the weights, epoch 2's first loss is NaN.
  const fs::path run = fresh_dir("nan");
  TrainConfig c = small(cache_no_val(), run);
  c.batch = 64;
  c.lr = 1e30;
  c.epochs = 3;
  const std::string e = error_of([&] { train_model(c); });
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
  EXPECT_NE(e.find("epoch 2"), std::string::npos) << e;
  const SafeTensors last = read_safetensors(run / "checkpoints" / "last.safetensors");
  EXPECT_EQ(last.metadata_at("epoch"), "1");
  const ModelBundle m = load_model(run / "model.safetensors");
  for (size_t i = 0; i < m.weights.size(); ++i) ASSERT_TRUE(std::isfinite(m.weights[i])) << i;
  // The CLI reports it and exits non-zero.
  const fs::path run2 = fresh_dir("nan_cli");
  const std::string cmd = std::string("'") + TG_CLI_PATH + "' train --data '" + cache_no_val().string() + "' --out '" +
                          run2.string() + "' --epochs 3 --batch 64 --chunk 64 --hidden 16 --lr 1e30 --quiet > /dev/null 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(run2 / "checkpoints" / "last.safetensors"));
}

TEST(Train, SameSeedAndThreadsGiveTheSameModel) {
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b"), d = fresh_dir("det_d");
  TrainConfig c = small(cache(), a);
  c.feedback = Feedback::scheduled;
  c.epochs = 1;
  train_model(c);
  c.out = b;
  train_model(c);
  expect_same_state(a / "checkpoints" / "last.safetensors", b / "checkpoints" / "last.safetensors");
  c.out = d;
  c.seed = 6;
  train_model(c);
  EXPECT_FALSE(read_safetensors(a / "model.safetensors").get("joint.weight") ==
               read_safetensors(d / "model.safetensors").get("joint.weight"));
}

TEST(Train, LearnsWellBelowTheMeanPoseBaseline) {
  // Mean pose = 0 in normalised space: its MSE is the mean of y^2 over exactly the frames used.
  const DatasetCache dc = read_cache(cache());
  auto baseline = [&](const std::string& split) {
    std::vector<std::string> notes;
    const ChunkSet cs = make_chunks(dc, split, 64, 64, notes);
    double sum = 0;
    size_t n = 0;
    for (int64_t s : cs.starts)
      for (size_t i = size_t(s) * cs.output_dim; i < size_t(s + 64) * cs.output_dim; ++i, ++n)
        sum += double(cs.y[i]) * cs.y[i];
    return sum / double(std::max<size_t>(n, 1));
  };
  const double val_base = baseline("val"), trn_base = baseline("trn");
  ASSERT_GT(val_base, 0);
  TrainConfig c = small(cache(), fresh_dir("learn"));
  c.hidden = 32;
  c.epochs = 25;  // 6 batches an epoch: 150 steps
  const TrainResult r = train_model(c);
  ASSERT_TRUE(r.metrics.back().val);
  // The synthetic motion has an audio-independent sway, and which hand an utterance uses is
  // random (docs/synth.md), so free-running val MSE cannot reach 0; measured about 0.81 of the
  // baseline here (0.69 before the hands were used unevenly; longer training overfits).
  const double val_mse = r.metrics.back().val->mse, trn_mse = r.metrics.back().train.mse;
  EXPECT_LT(val_mse, 0.87 * val_base) << "val mse " << val_mse << ", baseline " << val_base;
  EXPECT_LT(trn_mse, 0.75 * trn_base) << "train mse " << trn_mse << ", baseline " << trn_base;
  EXPECT_LT(r.metrics.back().train.total, 0.5 * r.metrics.front().train.total);
}

TEST(Train, MicAugmentedRunResumesBitExactlyAndDiffersFromClean) {
  const fs::path straight = fresh_dir("aug_straight"), split = fresh_dir("aug_split"), clean = fresh_dir("aug_clean");
  TrainConfig a = small(cache(), straight);
  a.augment = "mic";
  const TrainResult ra = train_model(a);
  TrainConfig b = a;
  b.out = split;
  b.max_steps = 8;  // inside epoch 2 (6 batches per epoch) (the augmentation of epoch 2 is redrawn on resume)
  train_model(b);
  b.max_steps = 0;
  b.resume = true;
  const TrainResult rb = train_model(b);
  expect_same_state(straight / "checkpoints" / "last.safetensors", split / "checkpoints" / "last.safetensors");
  expect_same_metrics(ra.metrics, rb.metrics);
  const TrainResult rc = train_model(small(cache(), clean));
  EXPECT_NE(ra.metrics.front().train.total, rc.metrics.front().train.total);  // the inputs changed
  // The augmentation is a setting of the run.
  TrainConfig c = small(cache(), clean);
  c.resume = true;
  c.augment = "mic";
  EXPECT_NE(error_of([&] { train_model(c); }).find("augment"), std::string::npos);
  c.augment = "loud";
  EXPECT_NE(error_of([&] { c.Validate(); }).find("TrainConfig.augment"), std::string::npos);
}
