#include "cache_motion.hpp"

#include <cstdio>
#include <memory>

#include "motion/motion_features.hpp"
#include "motion/savgol.hpp"
#include "transgesture/error.hpp"

namespace transgesture::cli {

namespace {

struct Template {
  Motion motion;
  std::vector<int> joints;     // cache joints in the skeleton
  std::vector<double> frame0;  // template pose
};

Template cache_template(const DatasetCache& cache) {
  Template t;
  t.motion = parse_bvh(cache.skeleton_bvh, (cache.dir / "index.json").string());
  t.joints = resolve_joint_names(t.motion.skeleton, cache.joints, "cache joints");
  const size_t ch = static_cast<size_t>(t.motion.skeleton.NumChannels());
  t.frame0.assign(t.motion.values.begin(), t.motion.values.begin() + ch);
  return t;
}

FrameMatrix to_positions(const Template& t, const DatasetCache& cache, const FrameMatrix& e,
                         const std::vector<std::string>& joints, double fps) {
  const Motion m = motion_from_expmaps(t.motion.skeleton, t.frame0, t.joints, e, 1.0 / cache.fps);
  return fgd::motion_positions(m, joints, fps);
}

}  // namespace

FrameMatrix cache_expmaps_to_positions(const DatasetCache& cache, const FrameMatrix& e,
                                       const std::vector<std::string>& joints, double fps) {
  return to_positions(cache_template(cache), cache, e, joints, fps);
}

std::vector<std::string> cache_joint_names(const DatasetCache& cache, const std::string& spec) {
  return fgd::joint_names(cache_template(cache).motion.skeleton, spec);
}

std::vector<FrameMatrix> cache_positions(const DatasetCache& cache, const std::string& split,
                                         const std::vector<std::string>& joints, double fps) {
  const Template t = cache_template(cache);
  std::vector<FrameMatrix> out;
  for (const CacheTake* take : cache.split(split)) {
    const TakeArrays a = load_take(cache, *take);
    FrameMatrix e(a.frames, cache.output_dim());
    for (Eigen::Index i = 0; i < e.size(); ++i) e.data()[i] = a.motion[i];
    out.push_back(to_positions(t, cache, e, joints, fps));
  }
  return out;
}

CheckpointHook fgd_checkpoint_hook(const std::filesystem::path& cache_dir, const std::filesystem::path& extractor) {
  auto cache = std::make_shared<DatasetCache>(read_cache(cache_dir));
  auto ex = std::make_shared<fgd::FgdExtractor>(fgd::load_extractor(extractor));
  if (cache->split("val").empty()) fail(cache_dir.string(), "train --fgd: the cache has no val takes");
  auto gt = std::make_shared<std::vector<FrameMatrix>>(cache_positions(*cache, "val", ex->joints, ex->fps));
  auto tmpl = std::make_shared<Template>(cache_template(*cache));
  return [cache, ex, gt, tmpl](const Model<float>& net, int epoch) {
    std::vector<FrameMatrix> pred;
    for (const CacheTake* take : cache->split("val")) {
      const TakeArrays a = load_take(*cache, *take);
      const int in = cache->input_dim();
      std::vector<float> x(a.mfcc.size());  // [frames, n_mfcc], standardised as in training
      for (size_t i = 0; i < x.size(); ++i)
        x[i] = static_cast<float>((a.mfcc[i] - cache->input_mean[i % in]) / cache->input_std[i % in]);
      const std::vector<float> y = net.run(x.data(), static_cast<int>(a.frames));
      FrameMatrix z(a.frames, cache->output_dim());
      for (Eigen::Index i = 0; i < z.size(); ++i) z.data()[i] = y[i];
      const FrameMatrix e = savgol_filter(cache->output_stats.denormalize(z));
      pred.push_back(to_positions(*tmpl, *cache, e, ex->joints, ex->fps));
    }
    const fgd::FgdResult r = fgd::fgd_between(*ex, *gt, pred);
    char line[256];
    std::snprintf(line, sizeof line, "epoch %d: val FGD %.3f (raw %.1f; %d windows) with extractor %s", epoch, r.feature,
                  r.raw, r.windows_pred, ex->checksum.c_str());
    return std::string(line);
  };
}

}  // namespace transgesture::cli
