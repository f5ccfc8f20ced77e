// `transgesture fgd train` (an FGD feature extractor from ground-truth motion, as the GENEA
// numerical evaluations train theirs) and `fgd distance` (Fréchet distance of two feature sets).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cache_motion.hpp"
#include "data/dataset.hpp"
#include "eval/frechet.hpp"
#include "fgd/extractor.hpp"
#include "registry.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"

namespace fs = std::filesystem;
namespace tg = transgesture;

namespace {

struct TrainArgs {
  std::string data, out;
  tg::fgd::FgdTrainConfig config;
  bool quiet = false;
};

void run_train(TrainArgs& a) {
  a.config.progress = !a.quiet;
  a.config.Validate();
  std::error_code ec;
  std::vector<tg::FrameMatrix> clips;
  std::vector<std::string> joints;
  fs::path src = fs::path(a.data).lexically_normal();
  if (src.filename().empty()) src = src.parent_path();  // "corpus/"
  nlohmann::json data = {{"source", src.filename().string()}};
  if (fs::exists(fs::path(a.data) / "index.json", ec)) {
    const tg::DatasetCache cache = tg::read_cache(a.data);
    joints = tg::cli::cache_joint_names(cache, a.config.joints);
    clips = tg::cli::cache_positions(cache, "trn", joints, a.config.fps);
    if (clips.empty()) tg::fail(a.data, "the cache has no trn takes");
    data["kind"] = "cache trn";
    for (const tg::CacheTake* t : cache.split("trn")) data["takes"].push_back(t->name);
  } else {
    joints = tg::fgd::joint_names(tg::read_bvh(tg::fgd::bvh_files(a.data).front()).skeleton, a.config.joints);
    std::vector<std::string> names;
    clips = tg::fgd::load_bvh_positions(a.data, joints, a.config.fps, &names);
    data["kind"] = "bvh";
    data["takes"] = names;
  }
  int64_t frames = 0;
  for (const auto& c : clips) frames += c.rows();
  data["clips"] = clips.size();
  data["frames"] = frames;
  tg::fgd::FgdExtractor e = tg::fgd::train_extractor(clips, joints, a.config, data);
  tg::fgd::save_extractor(a.out, e);
  std::printf("%s\nfinal loss %.4f; wrote %s\n", e.describe().c_str(), e.training["final_loss"].get<double>(),
              a.out.c_str());
}

tg::FrameMatrix load_features(const std::string& path) {
  const tg::NpyArray a = tg::read_npy(path);
  if (a.shape.size() != 2) tg::fail(path, "expected a 2-D array [samples, features]");
  tg::FrameMatrix m(a.rows(), a.cols());
  for (size_t i = 0; i < a.data.size(); ++i) m.data()[i] = a.data[i];
  return m;
}

void run_distance(const std::string& a, const std::string& b) {
  const tg::FrameMatrix x = load_features(a), y = load_features(b);
  if (x.cols() != y.cols())
    tg::fail(a + " vs " + b, "feature dimensions differ (" + std::to_string(x.cols()) + " vs " + std::to_string(y.cols()) + ")");
  std::printf("%.6f\n", tg::frechet_distance(x, y));
}

tg::cli::Register reg([](CLI::App& app) {
  CLI::App* g = tg::cli::group(app, "fgd", "Fréchet Gesture Distance: feature extractors and distances");
  auto t = std::make_shared<TrainArgs>();
  CLI::App* tr = g->add_subcommand("train", "Train an FGD feature extractor on ground-truth motion (GENEA's autoencoder)");
  tr->add_option("--data", t->data, "Folder of .bvh files, a GENEA-layout root (uses trn/bvh) or a feature cache")->required();
  tr->add_option("--out", t->out, "Extractor file to write (.safetensors)")->required();
  tr->add_option("--window", t->config.window, "Frames per sample: 30 (default), 60 or 90")
      ->check(CLI::IsMember({30, 60, 90}));
  tr->add_option("--epochs", t->config.epochs, "Epochs (default 10)");
  tr->add_option("--batch", t->config.batch, "Batch size (default 64)");
  tr->add_option("--seed", t->config.seed, "Random seed (default 1)");
  tr->add_option("--joints", t->config.joints, "Joint set (default upper-body) or a file of joint names");
  tr->add_flag("--quiet", t->quiet, "No progress bar");
  tr->callback([t] { run_train(*t); });

  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* d = g->add_subcommand("distance", "Fréchet distance of two feature sets A.npy B.npy (rows are samples)");
  d->add_option("files", *files, "A.npy B.npy")->required()->expected(2);
  d->callback([files] { run_distance((*files)[0], (*files)[1]); });
});

}  // namespace
