// `transgesture demo`: the newcomer's first run. Every step is this same program run with
// the subcommand a user would type, so the demo doubles as a worked example of the CLI.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "registry.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

extern char** environ;

namespace {
namespace fs = std::filesystem;
using transgesture::fail;

struct DemoConfig {
  fs::path out = "demo-out";
  int trn = 12, val = 2, tst = 1;
  double minutes = 1.0;
  int epochs = 6;
  int hidden = 128;
  int stride = 32;  // overlapping chunks: many more optimiser steps from a few minutes of data
  int batch = 32;
  double lambda_vel = 1;
  // synth --emphasis-db. With 6 dB, --lambda-vel 300, --batch 8 and --epochs 8 the model
  // learns the beats on the val takes, but not yet on held-out voices (README, issue 18).
  double emphasis_db = 0;
  bool statistical_losses = true;  // off: the paper's ablation (lambda_mean = lambda_var = 0)
  uint64_t seed = 2022;
  bool render = true;
  bool augment = true;     // train --augment mic: robust to microphones
  std::string voices;      // synth --voices; empty: synth's default (flite when built in)
  int speakers = 6;        // each of flite's three voices with two speaking styles
};

// Held-out speech for `response`: voices and sentences the corpus never uses (its espeak-ng
// voices, with --voices flite,espeak, are en-us+m3, en-us+f2, en+m1 and en+f4; its sentences
// come from a small lexicon). 12 clips of 6-11 s, so that the mean over the mismatched pairs is
// a steady chance level; scripts/real-speech speaks the same ones.
struct HeldOut {
  const char *voice, *speed, *text;
};
constexpr HeldOut kHeldOut[] = {
    {"en-us+m5", "150", "Good morning everyone. Today I would like to talk about rivers, and why cities grow "
                        "beside them. Water brings trade, food and power, but floods bring danger."},
    {"en+f3", "185", "Honestly, I never expected the train to be that late. We waited for almost an hour, "
                     "and then they told us it was cancelled!"},
    {"en-us+m1", "130", "Please remember to close the windows before you leave. The forecast says there will be "
                        "a storm tonight, with strong winds."},
    {"en-gb+f5", "165", "My grandfather built this table himself, forty years ago. It is heavy, a little "
                        "crooked, and absolutely perfect."},
    {"en+m2", "160", "So here is the plan. First we find the key. Then, and only then, we open the door. "
                     "Nobody touches anything else."},
    {"en-us+f1", "175", "I love the smell of fresh bread in the morning. My neighbour bakes every Sunday, and "
                        "she always brings us a loaf."},
    {"en-gb+m6", "140", "The committee met on Tuesday. After a long discussion, they decided to postpone the "
                        "vote until next spring."},
    {"en-us+f5", "155", "Wait. Did you hear that? Something fell in the kitchen. I think the cat is on the shelf again."},
    {"en-sc+m4", "150", "Mountains look close on a clear day, but the walk takes hours. Bring water, a map, and a "
                        "warm jacket."},
    {"en+f1", "170", "Numbers can be beautiful. One, two, three, five, eight, thirteen. Each one is the sum of "
                     "the two before it."},
    {"en-us+m7", "145", "Last summer we drove along the coast for two weeks. We slept in small towns and ate "
                        "fish every single night."},
    {"en-gb-x-rp+f3", "160", "Could you speak a little louder, please? The microphone is not working, and the "
                             "people at the back cannot hear you."}};

int run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return 127;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

// Shortest text for a double (std::to_string prints "1.000000").
std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string self_path() { return fs::read_symlink("/proc/self/exe").string(); }

bool have_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "";
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = p.find(':', start);
    const std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!dir.empty() && access((fs::path(dir) / name).c_str(), X_OK) == 0) return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

class Steps {
 public:
  explicit Steps(int total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  void step(const std::string& what, std::vector<std::string> args) {
    std::printf("\n[%d/%d] %s\n  $ transgesture", ++n_, total_, what.c_str());
    for (const auto& a : args) std::printf(" %s", a.c_str());
    std::printf("\n");
    std::fflush(stdout);
    args.insert(args.begin(), self_path());
    if (int rc = run(args); rc != 0) fail("demo", "step '" + what + "' failed with exit code " + std::to_string(rc));
  }
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  int n_ = 0, total_;
  std::chrono::steady_clock::time_point start_;
};

// FGD and beat consistency of the model beside the baselines (evaluation.json "field").
void print_field(const nlohmann::json& ev) {
  if (!ev.contains("field") || !ev["field"].contains("rows")) return;
  auto get = [](const nlohmann::json& r, const char* k) { return r.contains(k) && r[k].is_number() ? r[k].get<double>() : NAN; };
  std::printf("  FGD (lower = closer to the ground truth's motion distribution) and beat consistency:\n");
  for (const auto& r : ev["field"]["rows"])
    std::printf("    %-18s FGD %8.3f   beat consistency %.3f\n", r.value("name", std::string("?")).c_str(), get(r, "fgd"),
                get(r, "beat_consistency"));
}

void print_summary(const DemoConfig& c, const nlohmann::json& ev, bool espeak, double secs) {
  const fs::path o = c.out;
  std::printf("\nDone in %.0f s. Outputs under %s/:\n", secs, o.string().c_str());
  std::printf("  corpus/          synthetic speech + gestures in the GENEA 2022 layout (trn/ val/ tst/)\n");
  std::printf("  cache/           MFCC and exponential-map features (index.json + .npy)\n");
  std::printf("  run/             model.safetensors, metrics.csv (loss per epoch), checkpoints/\n");
  std::printf("  generated/       BVH gestures for the held-out val speech%s\n", espeak ? " and for espeak-ng speech" : "");
  std::printf("  fgd.safetensors  FGD feature extractor trained on the synthetic training motion\n");
  std::printf("  evaluation.json  objective measures of generated vs ground-truth val motion, and baselines\n");
  if (c.render) std::printf("  video/           side-by-side MP4 (generated | ground truth) and PNG contact sheets\n");
  const auto& s = ev.contains("overall") ? ev["overall"] : ev;
  auto num = [&](const char* a, const char* b) -> double {
    if (s.contains(a) && s[a].contains(b) && s[a][b].is_number()) return s[a][b].get<double>();
    return NAN;
  };
  std::printf("\nWhat the numbers mean (full table in evaluation.json; see docs/evaluation.md):\n");
  std::printf("  std ratio (generated / ground truth) of the joint angles: %.2f — how much of the natural\n"
              "    motion range the model reproduces (the paper reached 0.39 on GENEA data).\n", num("expmap", "std_ratio"));
  std::printf("  Hellinger distance of joint-speed histograms: %.3f — 0 means the speed distributions match.\n",
              num("positions", "hellinger_speed"));
  print_field(ev);
  std::printf("  This demo trains %d epochs (hidden size %d, batches of %d chunks every %d frames, velocity loss x%g)\n"
              "    on %d synthetic minutes; the paper trained 10 epochs (hidden size 256, batches of 32 non-overlapping\n"
              "    chunks, velocity loss x1) on ~18 h of GENEA data.\n",
              c.epochs, c.hidden, c.batch, c.stride, c.lambda_vel, static_cast<int>(c.trn * c.minutes));
}

void run_demo(const DemoConfig& c) {
  const fs::path o = c.out;
  fs::create_directories(o);
  const bool espeak = have_program("espeak-ng");
  const std::string seed = std::to_string(c.seed);
  // synth, prepare, train, generate, fgd train, evaluate; espeak adds a generate and a response; render 2 (+1 for espeak).
  Steps s(6 + 2 * espeak + (c.render ? 2 + espeak : 0));
  std::vector<std::string> synth = {"synth", "--out", (o / "corpus").string(), "--seed", seed, "--trn", std::to_string(c.trn),
                                    "--val", std::to_string(c.val), "--tst", std::to_string(c.tst), "--minutes", number(c.minutes)};
  if (!c.voices.empty()) synth.insert(synth.end(), {"--voices", c.voices});
  synth.insert(synth.end(), {"--speakers", std::to_string(c.speakers), "--emphasis-db", number(c.emphasis_db)});
  s.step("Synthesise a speech-and-gesture corpus", synth);
  s.step("Extract features into a cache", {"prepare", "--data", (o / "corpus").string(), "--out", (o / "cache").string()});
  std::vector<std::string> train = {"train", "--data", (o / "cache").string(), "--out", (o / "run").string(), "--epochs",
                                    std::to_string(c.epochs), "--hidden", std::to_string(c.hidden), "--stride",
                                    std::to_string(c.stride), "--batch", std::to_string(c.batch), "--lambda-vel",
                                    number(c.lambda_vel), "--seed", seed};
  if (!c.statistical_losses) train.insert(train.end(), {"--lambda-mean", "0", "--lambda-var", "0"});
  if (c.augment) train.insert(train.end(), {"--augment", "mic"});
  s.step("Train a small TransGesture model (fewer epochs than the paper)", train);
  const std::string model = (o / "run" / "model.safetensors").string();
  s.step("Generate gestures for held-out speech", {"generate", "--model", model, "--audio", (o / "corpus/val/wav").string(),
         "--out", (o / "generated/val").string()});
  if (espeak) {
    fs::create_directories(o / "speech");
    const std::string wav = (o / "speech/espeak.wav").string();
    std::printf("\n  $ espeak-ng -w %s \"...\"\n", wav.c_str());
    if (run({"/usr/bin/env", "espeak-ng", "-w", wav, "Hello! This is real synthetic speech from espeak. "
             "The model has only ever heard our toy voices, so see how its gestures follow this voice."}) != 0)
      fail("demo", "espeak-ng failed");
    s.step("Generate gestures for espeak-ng speech", {"generate", "--model", model, "--audio", wav, "--out", (o / "generated/espeak.bvh").string()});
    std::vector<std::string> response = {"response", "--model", model, "--corpus", (o / "corpus/trn/wav").string(),
                                         "--json", (o / "response.json").string(), "--audio"};
    for (size_t i = 0; i < std::size(kHeldOut); ++i) {
      const std::string h = (o / "speech" / ("heldout_" + std::to_string(i) + ".wav")).string();
      if (run({"/usr/bin/env", "espeak-ng", "-v", kHeldOut[i].voice, "-s", kHeldOut[i].speed, "-w", h, kHeldOut[i].text}) != 0)
        fail("demo", "espeak-ng failed");
      response.push_back(h);
    }
    s.step("Measure the response to held-out espeak-ng voices: own vs another clip's audio, clean and noisy", response);
  }
  const std::string fgd = (o / "fgd.safetensors").string();
  s.step("Train an FGD feature extractor on the training motion (GENEA's autoencoder)",
         {"fgd", "train", "--data", (o / "corpus").string(), "--out", fgd, "--seed", seed});
  s.step("Evaluate against the held-out ground truth, beside the baselines",
         {"evaluate", "--pred", (o / "generated/val").string(), "--gt", (o / "corpus/val/bvh").string(), "--fgd", fgd,
          "--audio", (o / "corpus/val/wav").string(), "--baselines", "--speech", (o / "corpus/val").string(), "--json", (o / "evaluation.json").string()});
  const std::string take = "val_2022_v1_000";
  const std::string gen = (o / "generated/val" / (take + ".bvh")).string();
  const std::string gt = (o / "corpus/val/bvh" / (take + ".bvh")).string();
  const std::string audio = (o / "corpus/val/wav" / (take + ".wav")).string();
  if (c.render) {
    fs::create_directories(o / "video");
    s.step("Render generated | ground truth side by side, with audio", {"render", "--bvh", gen, "--audio", audio, "--compare", gt,
           "--out", (o / "video" / (take + "_compare.mp4")).string()});
    s.step("Render a contact sheet", {"render", "--bvh", gen, "--compare", gt, "--out", (o / "video" / (take + "_sheet.png")).string()});
    if (espeak)
      s.step("Render the espeak-ng gestures", {"render", "--bvh", (o / "generated/espeak.bvh").string(), "--audio",
             (o / "speech/espeak.wav").string(), "--out", (o / "video/espeak.mp4").string()});
  }
  nlohmann::json ev = nlohmann::json::object();
  try {
    ev = nlohmann::json::parse(transgesture::read_file(o / "evaluation.json"));
  } catch (const nlohmann::json::exception& e) {
    fail((o / "evaluation.json").string(), e.what());
  }
  print_summary(c, ev, espeak, s.seconds());
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto c = std::make_shared<DemoConfig>();
  CLI::App* cmd = app.add_subcommand("demo", "Synthesise data, train a small model, generate, evaluate and render (a few minutes)");
  cmd->add_option("--out", c->out, "Output folder")->capture_default_str();
  cmd->add_option("--epochs", c->epochs, "Training epochs")->capture_default_str();
  cmd->add_option("--hidden", c->hidden, "Hidden size of the network")->capture_default_str();
  cmd->add_option("--trn", c->trn, "Training takes")->capture_default_str();
  cmd->add_option("--minutes", c->minutes, "Minutes per take")->capture_default_str();
  cmd->add_option("--seed", c->seed, "Random seed")->capture_default_str();
  cmd->add_option("--stride", c->stride, "Frames between training chunk starts")->capture_default_str();
  cmd->add_option("--batch", c->batch, "Chunks per training batch")->capture_default_str();
  cmd->add_option("--lambda-vel", c->lambda_vel, "Weight of the velocity loss")->capture_default_str();
  cmd->add_option("--emphasis-db", c->emphasis_db, "synth --emphasis-db: stressed vowels of the TTS voices raised by this")
      ->capture_default_str();
  cmd->add_flag("--no-statistical-losses", [c](int64_t) { c->statistical_losses = false; },
                "Ablation: train without the mean and variance losses");
  cmd->add_flag("--no-augment", [c](int64_t) { c->augment = false; }, "Train without microphone augmentation");
  cmd->add_option("--voices", c->voices, "Corpus speech (synth --voices): flite,espeak, one of them, or pulse");
  cmd->add_flag("--no-render", [c](int64_t) { c->render = false; }, "Skip the videos and contact sheets");
  cmd->callback([c] { run_demo(*c); });
});

}  // namespace
