#include "fgd/extractor.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <span>

#include "eval/frechet.hpp"
#include "fgd/embedding_net.hpp"
#include "model/model_file.hpp"
#include "model/safetensors.hpp"
#include "motion/motion_features.hpp"
#include "nn/conv.hpp"
#include "nn/nn.hpp"
#include "transgesture/error.hpp"
#include "util/progress.hpp"
#include "util/random.hpp"

namespace transgesture::fgd {

void FgdTrainConfig::Validate() const {
  if (window < 14 || window > 10000) fail("fgd.window", "must be in [14, 10000] frames (30, 60 or 90 as GENEA)");
  if (epochs < 1) fail("fgd.epochs", "must be at least 1");
  if (batch < 2) fail("fgd.batch", "must be at least 2 (batch normalisation)");
  if (!(lr > 0) || !std::isfinite(lr)) fail("fgd.lr", "must be a positive number");
  if (!(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1)) fail("fgd.betas", "must be in [0, 1)");
  if (!(fps > 0) || fps > 10000) fail("fgd.fps", "must be in (0, 10000]");
  if (joints.empty()) fail("fgd.joints", "empty joint set");
}

std::string FgdExtractor::describe() const {
  std::string s = "FGD extractor " + (checksum.empty() ? std::string("(unsaved)") : checksum) + ": window " +
                  std::to_string(window) + " frames at " + std::to_string(static_cast<int>(std::lround(fps))) +
                  " fps, " + std::to_string(joints.size()) + " joints";
  if (training.contains("data")) {
    const auto& d = training["data"];
    s += ", trained on " + d.value("source", std::string("?")) + " (" + std::to_string(d.value("clips", 0)) +
         " clips, " + std::to_string(training.value("windows", 0)) + " windows, " +
         std::to_string(training.value("epochs", 0)) + " epochs)";
  }
  return s;
}

FrameMatrix motion_positions(const Motion& m0, const std::vector<std::string>& joints, double fps) {
  if (m0.num_frames < 1) fail("fgd", "motion has no frames");
  const Motion m = std::abs(m0.FrameRate() - fps) > 1e-6 * fps ? resample_motion(m0, fps) : m0;
  const std::vector<int> idx = resolve_joint_names(m.skeleton, joints, "fgd joints");
  const FrameMatrix all = joint_positions(m);
  FrameMatrix p(all.rows(), 3 * static_cast<Eigen::Index>(idx.size()));
  for (size_t j = 0; j < idx.size(); ++j) p.middleCols(3 * j, 3) = all.middleCols(3 * idx[j], 3);
  return p;
}

std::vector<std::filesystem::path> bvh_files(const std::filesystem::path& path0) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path path = path0;
  if (fs::is_directory(path / "trn" / "bvh", ec)) path /= fs::path("trn") / "bvh";
  if (!fs::exists(path, ec)) fail(path.string(), "no such file or folder");
  std::vector<fs::path> files;
  if (!fs::is_directory(path, ec)) return {path};
  for (const fs::directory_entry& d : fs::directory_iterator(path)) {
    std::string ext = d.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (d.is_regular_file() && ext == ".bvh") files.push_back(d.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) fail(path.string(), "no .bvh files in this folder");
  return files;
}

std::vector<FrameMatrix> load_bvh_positions(const std::filesystem::path& path, const std::vector<std::string>& joints,
                                            double fps, std::vector<std::string>* names) {
  std::vector<FrameMatrix> out;
  for (const std::filesystem::path& f : bvh_files(path)) {
    out.push_back(motion_positions(read_bvh(f), joints, fps));
    if (names) names->push_back(f.stem().string());
  }
  return out;
}

std::vector<std::string> joint_names(const Skeleton& skeleton, const std::string& spec) {
  std::vector<std::string> names;
  for (int i : resolve_joint_set(skeleton, spec)) names.push_back(skeleton.joints[i].name);
  return names;
}

FrameMatrix make_windows(const std::vector<FrameMatrix>& clips, int window, const std::vector<double>* mean,
                         const std::vector<double>* std) {
  if (clips.empty()) fail("fgd", "no clips");
  const Eigen::Index dim = clips[0].cols(), stride = std::max(1, window / 2);
  Eigen::Index n = 0;
  for (const FrameMatrix& c : clips) {
    if (c.cols() != dim) fail("fgd", "clips differ in dimension");
    for (Eigen::Index i = 0; i < c.rows() - window; i += stride) ++n;  // range(0, len − window, stride)
  }
  FrameMatrix w(n, window * dim);
  Eigen::Index r = 0;
  for (const FrameMatrix& c : clips)
    for (Eigen::Index i = 0; i < c.rows() - window; i += stride, ++r)
      for (int t = 0; t < window; ++t)
        for (Eigen::Index d = 0; d < dim; ++d) {
          double v = c(i + t, d);
          if (mean && std) v = (v - (*mean)[d]) / (*std)[d];
          w(r, t * dim + d) = v;
        }
  return w;
}

namespace {

void norm_stats(const std::vector<FrameMatrix>& clips, std::vector<double>& mean, std::vector<double>& sd) {
  const Eigen::Index dim = clips[0].cols();
  Eigen::VectorXd s = Eigen::VectorXd::Zero(dim), s2 = Eigen::VectorXd::Zero(dim);
  double n = 0;
  for (const FrameMatrix& c : clips) s += c.colwise().sum().transpose(), n += static_cast<double>(c.rows());
  const Eigen::VectorXd m = s / n;
  for (const FrameMatrix& c : clips) s2 += (c.rowwise() - m.transpose()).array().square().colwise().sum().matrix().transpose();
  mean.assign(m.data(), m.data() + dim);
  sd.resize(dim);
  for (Eigen::Index d = 0; d < dim; ++d) {
    const double v = std::sqrt(s2[d] / n);
    sd[d] = v > 1e-8 ? v : 1.0;  // a dimension that never moves (a fixed root) stays in cm
  }
}

}  // namespace

FgdExtractor train_extractor(const std::vector<FrameMatrix>& clips, const std::vector<std::string>& joints,
                             const FgdTrainConfig& c, const nlohmann::json& data) {
  c.Validate();
  if (clips.empty()) fail("fgd train", "no training clips");
  FgdExtractor e;
  e.window = c.window;
  e.fps = c.fps;
  e.joints = joints;
  norm_stats(clips, e.mean, e.std);
  const FrameMatrix w = make_windows(clips, c.window, &e.mean, &e.std);
  const int dim = e.dim(), n = static_cast<int>(w.rows()), steps = n / c.batch;
  if (steps < 1)
    fail("fgd train", "only " + std::to_string(n) + " windows of " + std::to_string(c.window) +
                          " frames; need at least one batch of " + std::to_string(c.batch));
  EmbeddingNet<float> net(dim, c.window);
  net.init(c.seed);
  nn::AdamConfig adam{c.lr, c.beta1, c.beta2, 1e-8};
  nn::AdamState state;
  std::mt19937_64 rng(c.seed ^ 0x9e3779b97f4a7c15ull);
  std::vector<int> order(n);
  std::vector<float> x(static_cast<size_t>(c.batch) * c.window * dim), recon(x.size()), grad(x.size());
  std::vector<float> feat(static_cast<size_t>(c.batch) * kFeatureDim);
  Progress progress("fgd train", static_cast<size_t>(steps) * c.epochs, "batches");
  progress.quiet = !c.progress;
  double last_epoch_loss = 0;
  for (int epoch = 0; epoch < c.epochs; ++epoch) {
    for (int i = 0; i < n; ++i) order[i] = i;
    for (int i = n - 1; i > 0; --i) std::swap(order[i], order[static_cast<int>(uniform01(rng) * (i + 1))]);
    double sum = 0;
    for (int s = 0; s < steps; ++s) {
      for (int b = 0; b < c.batch; ++b) {  // x [batch, window, dim]
        const auto row = w.row(order[static_cast<size_t>(s) * c.batch + b]);
        for (Eigen::Index k = 0; k < row.size(); ++k) x[static_cast<size_t>(b) * row.size() + k] = static_cast<float>(row[k]);
      }
      net.forward(c.batch, x.data(), true, feat.data(), recon.data());
      const double loss = nn::l1_motion_loss(c.batch, c.window, dim, recon.data(), x.data(), grad.data());
      std::fill(net.grads.begin(), net.grads.end(), 0.0f);
      net.backward(grad.data());
      nn::adam_step(adam, state, net.params.size(), net.params.data(), net.grads.data());
      sum += loss / c.batch;
      progress.set_note("epoch " + std::to_string(epoch + 1) + " loss " + std::to_string(sum / (s + 1)));
      progress.advance();
    }
    last_epoch_loss = sum / steps;
  }
  progress.finish();
  e.params = net.params;
  e.buffers = net.buffers;
  e.batches_tracked = net.batches_tracked;
  e.training = {{"data", data},        {"windows", n},          {"window", c.window}, {"stride", std::max(1, c.window / 2)},
                {"epochs", c.epochs},  {"batch", c.batch},      {"lr", c.lr},         {"betas", {c.beta1, c.beta2}},
                {"seed", c.seed},      {"fps", c.fps},          {"final_loss", last_epoch_loss},
                {"loss", "per window: mean L1 of positions + mean L1 of frame differences (z-normalised)"}};
  return e;
}

namespace {

SafeTensors to_safetensors(const FgdExtractor& e) {
  const EmbeddingNet<float> shape(e.dim(), e.window);
  if (e.params.size() != shape.params.size() || e.buffers.size() != shape.buffers.size())
    fail("fgd extractor", "parameter count does not match the architecture");
  SafeTensors st;
  for (const TensorInfo& t : shape.param_info())
    st.tensors[t.name] = Tensor::from_floats(t.shape, std::span(e.params).subspan(t.offset, t.size));
  for (const TensorInfo& t : shape.buffer_info())
    st.tensors[t.name] = Tensor::from_floats(t.shape, std::span(e.buffers).subspan(t.offset, t.size));
  for (const Layer& L : shape.layers())
    if (L.kind == LayerKind::BatchNorm) {
      const int64_t nbt = e.batches_tracked;
      st.tensors[L.name + ".num_batches_tracked"] = Tensor::from_ints({}, std::span(&nbt, 1));
    }
  const int64_t d = e.dim();
  st.tensors["norm.mean"] = Tensor::from_doubles({d}, e.mean);
  st.tensors["norm.std"] = Tensor::from_doubles({d}, e.std);
  st.metadata = {{"format", "transgesture-fgd"},
                 {"version", "1"},
                 {"window", std::to_string(e.window)},
                 {"fps", nlohmann::json(e.fps).dump()},
                 {"joints", nlohmann::json(e.joints).dump()},
                 {"training", e.training.dump()}};
  return st;
}

}  // namespace

void save_extractor(const std::filesystem::path& path, FgdExtractor& e) {
  SafeTensors st = to_safetensors(e);
  e.checksum = tensor_checksum(st);
  st.metadata["checksum"] = e.checksum;
  write_safetensors(path, st);
}

FgdExtractor load_extractor(const std::filesystem::path& path) {
  const SafeTensors st = read_safetensors(path);
  const std::string where = path.string();
  if (!st.metadata.count("format") || st.metadata.at("format") != "transgesture-fgd")
    fail(where, "not an FGD extractor file (metadata format is not \"transgesture-fgd\")");
  if (st.metadata_at("version") != "1") fail(where, "unsupported FGD extractor version " + st.metadata_at("version"));
  FgdExtractor e;
  try {
    e.window = std::stoi(st.metadata_at("window"));
    e.fps = nlohmann::json::parse(st.metadata_at("fps")).get<double>();
    e.joints = nlohmann::json::parse(st.metadata_at("joints")).get<std::vector<std::string>>();
    e.training = nlohmann::json::parse(st.metadata_at("training"));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& ex) {
    fail(where, std::string("bad metadata: ") + ex.what());
  }
  if (e.joints.empty() || e.window < 14 || !(e.fps > 0)) fail(where, "bad metadata: window, fps or joints");
  e.checksum = st.metadata_at("checksum");
  if (tensor_checksum(st) != e.checksum) fail(where, "checksum mismatch: the file is damaged");
  const EmbeddingNet<float> shape(e.dim(), e.window);
  e.params.resize(shape.params.size());
  e.buffers.resize(shape.buffers.size());
  for (const TensorInfo& t : shape.param_info()) {
    const std::vector<float> v = st.require_shape(t.name, t.shape).to_floats();
    std::copy(v.begin(), v.end(), e.params.begin() + t.offset);
  }
  for (const TensorInfo& t : shape.buffer_info()) {
    const std::vector<float> v = st.require_shape(t.name, t.shape).to_floats();
    std::copy(v.begin(), v.end(), e.buffers.begin() + t.offset);
  }
  const int64_t d = e.dim();
  e.mean = st.require_shape("norm.mean", {d}).to_doubles();
  e.std = st.require_shape("norm.std", {d}).to_doubles();
  for (int64_t i = 0; i < d; ++i)
    if (!std::isfinite(e.mean[i]) || !(e.std[i] > 0)) fail(where, "norm.mean/std: not finite or std <= 0");
  for (float v : e.params)
    if (!std::isfinite(v)) fail(where, "weights contain NaN or infinite values");
  return e;
}

FrameMatrix extract_features(const FgdExtractor& e, const FrameMatrix& windows) {
  if (windows.cols() != static_cast<Eigen::Index>(e.window) * e.dim()) fail("fgd", "windows do not fit the extractor");
  EmbeddingNet<float> net(e.dim(), e.window);
  net.params = e.params;
  net.buffers = e.buffers;
  FrameMatrix out(windows.rows(), kFeatureDim);
  const int chunk = 256;
  std::vector<float> x, f;
  for (Eigen::Index r0 = 0; r0 < windows.rows(); r0 += chunk) {
    const int n = static_cast<int>(std::min<Eigen::Index>(chunk, windows.rows() - r0));
    x.resize(static_cast<size_t>(n) * windows.cols());
    f.resize(static_cast<size_t>(n) * kFeatureDim);
    for (int i = 0; i < n; ++i)
      for (Eigen::Index k = 0; k < windows.cols(); ++k) x[i * windows.cols() + k] = static_cast<float>(windows(r0 + i, k));
    net.encode(n, x.data(), f.data());
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < kFeatureDim; ++k) out(r0 + i, k) = f[static_cast<size_t>(i) * kFeatureDim + k];
  }
  return out;
}

nlohmann::json FgdResult::to_json() const {
  return {{"fgd", feature}, {"fgd_raw", raw}, {"windows_gt", windows_gt}, {"windows_pred", windows_pred}};
}

FgdResult fgd_between(const FgdExtractor& e, const std::vector<FrameMatrix>& gt, const std::vector<FrameMatrix>& pred) {
  const FrameMatrix wg = make_windows(gt, e.window, &e.mean, &e.std), wp = make_windows(pred, e.window, &e.mean, &e.std);
  if (wg.rows() < 2 || wp.rows() < 2)
    fail("fgd", "need at least 2 windows of " + std::to_string(e.window) + " frames on each side (got " +
                    std::to_string(wg.rows()) + " gt, " + std::to_string(wp.rows()) + " pred)");
  FgdResult r;
  r.windows_gt = static_cast<int>(wg.rows());
  r.windows_pred = static_cast<int>(wp.rows());
  r.feature = frechet_distance(extract_features(e, wg), extract_features(e, wp));
  r.raw = frechet_distance(wg, wp);
  return r;
}

}  // namespace transgesture::fgd
