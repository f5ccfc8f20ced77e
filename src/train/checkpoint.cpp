// Training checkpoints (safetensors) and metrics.csv.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "model/model_file.hpp"
#include "model/safetensors.hpp"
#include "train/train.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "transgesture-checkpoint";

json terms_json(const nn::LossTerms& t) {
  return {{"total", t.total}, {"mse", t.mse}, {"vel", t.vel}, {"mean", t.mean}, {"var", t.var}};
}
nn::LossTerms terms_from(const json& j) {
  nn::LossTerms t;
  t.total = j.at("total").get<double>();
  t.mse = j.at("mse").get<double>();
  t.vel = j.at("vel").get<double>();
  t.mean = j.at("mean").get<double>();
  t.var = j.at("var").get<double>();
  return t;
}

json metrics_json(const std::vector<MetricsRow>& rows) {
  json a = json::array();
  for (const auto& r : rows) {
    json o = {{"epoch", r.epoch}, {"step", r.step}, {"train", terms_json(r.train)}, {"frames_per_s", r.frames_per_s}};
    o["val"] = r.val ? terms_json(*r.val) : json(nullptr);
    a.push_back(o);
  }
  return a;
}
std::vector<MetricsRow> metrics_from(const json& a) {
  std::vector<MetricsRow> rows;
  for (const auto& o : a) {
    MetricsRow r;
    r.epoch = o.at("epoch").get<int>();
    r.step = o.at("step").get<int64_t>();
    r.train = terms_from(o.at("train"));
    if (!o.at("val").is_null()) r.val = terms_from(o.at("val"));
    r.frames_per_s = o.at("frames_per_s").get<double>();
    rows.push_back(r);
  }
  return rows;
}

json sums_json(const EpochSums& s) {
  return {{"total", s.total},         {"mse", s.mse},       {"vel", s.vel},         {"mean", s.mean},
          {"var", s.var},             {"sequences", s.sequences}, {"frames", s.frames}, {"seconds", s.seconds}};
}
EpochSums sums_from(const json& j) {
  EpochSums s;
  s.total = j.at("total").get<double>();
  s.mse = j.at("mse").get<double>();
  s.vel = j.at("vel").get<double>();
  s.mean = j.at("mean").get<double>();
  s.var = j.at("var").get<double>();
  s.sequences = j.at("sequences").get<int64_t>();
  s.frames = j.at("frames").get<int64_t>();
  s.seconds = j.at("seconds").get<double>();
  return s;
}

std::vector<int64_t> shape64(const std::vector<int>& s) { return {s.begin(), s.end()}; }

}  // namespace

void EpochSums::add(const nn::LossTerms& t, int count, int chunk) {
  total += t.total * count;
  mse += t.mse * count;
  vel += t.vel * count;
  mean += t.mean * count;
  var += t.var * count;
  sequences += count;
  frames += int64_t(count) * chunk;
}

nn::LossTerms EpochSums::means() const {
  nn::LossTerms t;
  if (sequences == 0) return t;
  const double n = double(sequences);
  t.total = total / n;
  t.mse = mse / n;
  t.vel = vel / n;
  t.mean = mean / n;
  t.var = var / n;
  return t;
}

std::string metrics_csv(const std::vector<MetricsRow>& rows) {
  std::string s =
      "epoch,step,loss,mse,vel,mean,var,val_loss,val_mse,val_vel,val_mean,val_var,frames_per_s\n";
  char buf[64];
  auto field = [&](double v) {  // ",value" (not "," + string: a false -Wrestrict in GCC 12)
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    return std::string(buf);
  };
  for (const auto& r : rows) {
    s += std::to_string(r.epoch) + "," + std::to_string(r.step);
    for (double v : {r.train.total, r.train.mse, r.train.vel, r.train.mean, r.train.var}) s += field(v);
    if (r.val) {
      for (double v : {r.val->total, r.val->mse, r.val->vel, r.val->mean, r.val->var}) s += field(v);
    } else {
      s += ",,,,,";  // no validation split
    }
    s += field(r.frames_per_s) + "\n";
  }
  return s;
}

void check_resume_config(const TrainConfig& saved, const TrainConfig& now, const std::string& where) {
  auto differ = [&](const char* field, const std::string& a, const std::string& b) {
    if (a != b)
      fail(where, std::string("cannot resume: ") + field + " was " + a + " in the checkpoint, now " + b +
                      " (use the original value or another --out)");
  };
  auto num = [](double v) { return json(v).dump(); };
  differ("hidden", std::to_string(saved.hidden), std::to_string(now.hidden));
  differ("chunk", std::to_string(saved.chunk), std::to_string(now.chunk));
  differ("stride", std::to_string(saved.effective_stride()), std::to_string(now.effective_stride()));
  differ("batch", std::to_string(saved.batch), std::to_string(now.batch));
  differ("lr", num(saved.lr), num(now.lr));
  differ("feedback", to_string(saved.feedback), to_string(now.feedback));
  differ("lambda_vel", num(saved.loss.vel), num(now.loss.vel));
  differ("lambda_mean", num(saved.loss.mean), num(now.loss.mean));
  differ("lambda_var", num(saved.loss.var), num(now.loss.var));
  differ("seed", std::to_string(saved.seed), std::to_string(now.seed));
  differ("min_speech", num(saved.min_speech), num(now.min_speech));
  differ("augment", saved.augment, now.augment);
}

void write_checkpoint(const std::filesystem::path& path, const Model<float>& net, const nn::AdamState& adam,
                      const TrainConfig& cfg, const TrainState& st) {
  SafeTensors out;
  put_weights(net.config(), net.data(), out);
  auto params = const_cast<Model<float>&>(net).params();
  const float* base = net.data();
  const bool have_best = st.best_weights.size() == net.num_params();
  for (const auto& p : params) {
    const size_t off = size_t(p.data - base);
    auto put = [&](const std::string& prefix, const std::vector<float>& v) {
      if (v.size() != net.num_params()) fail(path.string(), "internal: state size mismatch for " + prefix);
      out.tensors[prefix + p.name] = Tensor::from_floats(shape64(p.shape), std::span<const float>(v.data() + off, p.size));
    };
    put("adam.m.", adam.m);
    put("adam.v.", adam.v);
    if (have_best) put("best.", st.best_weights);
  }
  std::ostringstream rng;
  rng << st.rng;
  auto& md = out.metadata;
  md["format"] = kFormat;
  md["version"] = "1";
  md["architecture"] = json(net.config()).dump();
  md["config"] = to_json(cfg).dump();
  md["adam_step"] = std::to_string(adam.step);
  md["rng"] = rng.str();
  md["epoch"] = std::to_string(st.epoch);
  md["step_in_epoch"] = std::to_string(st.step_in_epoch);
  md["global_step"] = std::to_string(st.global_step);
  md["sums"] = sums_json(st.sums).dump();
  md["best"] = json{{"epoch", st.best_epoch}, {"loss", st.best_loss}}.dump();
  md["metrics"] = metrics_json(st.metrics).dump();
  write_safetensors(path, out);
}

void read_checkpoint(const std::filesystem::path& path, const TrainConfig& cfg, Model<float>& net,
                     nn::AdamState& adam, TrainState& st) {
  const SafeTensors in = read_safetensors(path);
  const std::string where = path.string();
  if (!in.metadata.count("format") || in.metadata.at("format") != kFormat)
    fail(where, "not a transgesture training checkpoint (metadata 'format')");
  try {
    const ModelConfig saved_arch = json::parse(in.metadata_at("architecture")).get<ModelConfig>();
    const ModelConfig& a = net.config();
    auto arch = [&](const char* field, int was, int now) {
      if (was != now)
        fail(where, std::string("cannot resume: architecture ") + field + " was " + std::to_string(was) +
                        " in the checkpoint, now " + std::to_string(now));
    };
    arch("hidden", saved_arch.hidden, a.hidden);
    arch("input_dim (n_mfcc of the cache)", saved_arch.input_dim, a.input_dim);
    arch("output_dim (3 * joints of the cache)", saved_arch.output_dim, a.output_dim);
    arch("gru_layers", saved_arch.gru_layers, a.gru_layers);
    check_resume_config(train_config_from_json(json::parse(in.metadata_at("config"))), cfg, where);
    SafeTensors weights;  // take_weights rejects the optimiser's tensors
    weights.source = in.source;
    for (const auto& [name, t] : in.tensors)
      if (name.rfind("adam.", 0) != 0 && name.rfind("best.", 0) != 0) weights.tensors.emplace(name, t);
    take_weights(weights, net.config(), net.data());
    const size_t n = net.num_params();
    adam.m.assign(n, 0.f);
    adam.v.assign(n, 0.f);
    const bool have_best = in.has("best." + net.params().front().name);
    st.best_weights.assign(have_best ? n : 0, 0.f);
    const float* base = net.data();
    for (const auto& p : net.params()) {
      const size_t off = size_t(p.data - base);
      auto take = [&](const std::string& prefix, std::vector<float>& v) {
        const auto f = in.require_shape(prefix + p.name, shape64(p.shape)).to_floats();
        std::copy(f.begin(), f.end(), v.begin() + off);
      };
      take("adam.m.", adam.m);
      take("adam.v.", adam.v);
      if (have_best) take("best.", st.best_weights);
    }
    adam.step = std::stoll(in.metadata_at("adam_step"));
    std::istringstream rng(in.metadata_at("rng"));
    rng >> st.rng;
    if (rng.fail()) fail(where, "metadata 'rng' is not a std::mt19937_64 state");
    st.epoch = std::stoi(in.metadata_at("epoch"));
    st.step_in_epoch = std::stoll(in.metadata_at("step_in_epoch"));
    st.global_step = std::stoll(in.metadata_at("global_step"));
    st.sums = sums_from(json::parse(in.metadata_at("sums")));
    const json best = json::parse(in.metadata_at("best"));
    st.best_epoch = best.at("epoch").get<int>();
    st.best_loss = best.at("loss").get<double>();
    st.metrics = metrics_from(json::parse(in.metadata_at("metrics")));
  } catch (const json::exception& e) {
    fail(where, std::string("metadata: ") + e.what());
  } catch (const std::logic_error& e) {  // stoi/stoll
    fail(where, std::string("metadata: bad number (") + e.what() + ")");
  }
  if (st.epoch < 0 || st.step_in_epoch < 0 || st.global_step < 0 || adam.step != st.global_step)
    fail(where, "metadata: inconsistent epoch/step counters");
}

}  // namespace transgesture
