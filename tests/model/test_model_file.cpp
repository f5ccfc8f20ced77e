// Model files: round trip, and a clear error for every way a file can fail to fit.
#include <gtest/gtest.h>

#include <filesystem>

#include "model/model_file.hpp"
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

ModelBundle small_bundle() {
  ModelConfig c;
  c.hidden = 8;
  c.output_dim = 54;
  ModelBundle m(c);
  const std::vector<double> w = init_params(c, 3);
  m.weights.assign(w.begin(), w.end());
  m.input_mean.assign(13, 0.5);
  m.input_std.assign(13, 2.0);
  m.output_stats.mean.assign(54, 0.1);
  m.output_stats.scale.assign(54, 0.7);
  m.joints = named_joint_set("upper-body");
  m.skeleton_bvh = genea2022_skeleton_bvh();
  m.training = {{"epochs", 1}};
  return m;
}

fs::path temp(const std::string& name) {
  fs::path d = transgesture::test::scratch_root("tg_model_file");
  fs::create_directories(d);
  return d / name;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModelFile, RoundTripsWeightsStatisticsAndMetadata) {
  const ModelBundle m = small_bundle();
  save_model(temp("m.safetensors"), m);
  const ModelBundle r = load_model(temp("m.safetensors"));
  EXPECT_EQ(r.config.hidden, 8);
  EXPECT_EQ(r.weights, m.weights);
  EXPECT_EQ(r.input_std, m.input_std);
  EXPECT_EQ(r.output_stats.scale, m.output_stats.scale);
  EXPECT_EQ(r.joints, m.joints);
  EXPECT_EQ(r.skeleton_bvh, m.skeleton_bvh);
  EXPECT_EQ(r.training["epochs"], 1);
  // PyTorch names and shapes.
  const SafeTensors st = read_safetensors(temp("m.safetensors"));
  EXPECT_EQ(st.get("enc.gru.weight_hh_l1").shape, (std::vector<int64_t>{24, 8}));
  EXPECT_EQ(st.get("pre.fc_in.weight").shape, (std::vector<int64_t>{8, 54}));
  EXPECT_EQ(st.get("joint.weight").shape, (std::vector<int64_t>{54, 8}));
}

TEST(ModelFile, NamesWhatDoesNotFit) {
  SafeTensors st = model_to_safetensors(small_bundle());
  st.source = "x.safetensors";
  SafeTensors missing = st;
  missing.tensors.erase("enc.ln_out.bias");
  EXPECT_NE(error_of([&] { model_from_safetensors(missing); }).find("missing tensor 'enc.ln_out.bias'"), std::string::npos);

  SafeTensors shape = st;
  shape.tensors["joint.bias"] = Tensor::from_floats({53}, std::vector<float>(53, 0.f));
  EXPECT_NE(error_of([&] { model_from_safetensors(shape); }).find("joint.bias"), std::string::npos);

  SafeTensors extra = st;
  extra.tensors["enc.gru.weight_ih_l2"] = Tensor::from_floats({1}, std::vector<float>(1, 0.f));
  EXPECT_NE(error_of([&] { model_from_safetensors(extra); }).find("unexpected tensor 'enc.gru.weight_ih_l2'"), std::string::npos);

  SafeTensors joints = st;
  joints.metadata["joints"] = "[\"b_head\"]";
  EXPECT_NE(error_of([&] { model_from_safetensors(joints); }).find("joints"), std::string::npos);

  SafeTensors unknown = st;
  std::vector<std::string> names = small_bundle().joints;
  names[3] = "b_spine9";
  unknown.metadata["joints"] = nlohmann::json(names).dump();
  EXPECT_NE(error_of([&] { model_from_safetensors(unknown); }).find("b_spine9"), std::string::npos);

  SafeTensors fmt = st;
  fmt.metadata.erase("format");
  EXPECT_NE(error_of([&] { model_from_safetensors(fmt); }).find("not a transgesture model"), std::string::npos);

  SafeTensors arch = st;
  arch.metadata["architecture"] = "{not json";
  EXPECT_NE(error_of([&] { model_from_safetensors(arch); }).find("architecture"), std::string::npos);
}

TEST(ModelFile, TruncatedAndForeignFilesAreErrors) {
  save_model(temp("t.safetensors"), small_bundle());
  const std::string bytes = read_file(temp("t.safetensors"));
  for (size_t cut : {size_t{0}, size_t{5}, size_t{100}, bytes.size() / 2, bytes.size() - 1}) {
    write_file_atomic(temp("cut.safetensors"), bytes.substr(0, cut));
    EXPECT_THROW(load_model(temp("cut.safetensors")), Error) << "cut at " << cut;
  }
  write_file_atomic(temp("text.safetensors"), std::string("hello, I am not a model"));
  EXPECT_THROW(load_model(temp("text.safetensors")), Error);
  EXPECT_THROW(load_model(temp("absent.safetensors")), Error);
}

// A flipped bit anywhere in the tensor data is an error naming the file, not different motion.
TEST(ModelFile, CorruptWeightsFailTheChecksum) {
  const fs::path good = temp("checked.safetensors");
  save_model(good, small_bundle());
  const SafeTensors st = read_safetensors(good);
  ASSERT_TRUE(st.metadata.count("checksum"));
  EXPECT_EQ(st.metadata.at("checksum"), tensor_checksum(st));
  EXPECT_EQ(st.metadata.at("checksum").rfind("fnv1a64:", 0), 0u);

  const std::string bytes = read_file(good);
  uint64_t header = 0;
  for (int i = 7; i >= 0; --i) header = header << 8 | uint8_t(bytes[i]);
  const size_t data = 8 + header, n = bytes.size() - data;
  ASSERT_GT(n, 100u);
  for (size_t at : {data, data + n / 2, bytes.size() - 1}) {  // first, middle and last data byte
    std::string bad = bytes;
    bad[at] ^= 0x10;
    const fs::path p = temp("flipped.safetensors");
    write_file_atomic(p, bad);
    const std::string e = error_of([&] { load_model(p); });
    EXPECT_NE(e.find("checksum mismatch"), std::string::npos) << "byte " << at << ": " << e;
    EXPECT_NE(e.find(p.string()), std::string::npos) << e;
  }
}

// Files written before the checksum existed still load.
TEST(ModelFile, FilesWithoutChecksumStillLoad) {
  SafeTensors st = model_to_safetensors(small_bundle());
  st.metadata.erase("checksum");
  const fs::path p = temp("old.safetensors");
  write_safetensors(p, st);
  EXPECT_EQ(load_model(p).weights, small_bundle().weights);
}

// The capture frame rate round-trips; files from before it was recorded load with the model
// rate, and a bad value is an error naming the field.
TEST(ModelFile, SourceFpsRoundTripsAndDefaultsToTheModelRate) {
  ModelBundle m = small_bundle();
  m.fps = 25;
  m.source_fps = 100;
  SafeTensors st = model_to_safetensors(m);
  EXPECT_EQ(model_from_safetensors(st).source_fps, 100);
  st.metadata.erase("source_fps");
  const fs::path p = temp("old_fps.safetensors");
  write_safetensors(p, st);
  const ModelBundle r = load_model(p);
  EXPECT_EQ(r.fps, 25);
  EXPECT_EQ(r.source_fps, 25);
  for (const char* bad : {"-60", "0", "\"sixty\"", "[60]"}) {
    st.metadata["source_fps"] = bad;
    const std::string e = error_of([&] { model_from_safetensors(st); });
    EXPECT_NE(e, "") << bad;
    EXPECT_TRUE(e.find("source_fps") != std::string::npos || e.find("metadata") != std::string::npos) << e;
  }
}
