// Parity with PyTorch: golden files from tests/reference/make_model_golden.py (stock torch.nn
// modules in float64, H=8, D=6, batch 3, 7 frames, 2-layer GRUs, fixed weights).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "train/network.hpp"
#include "util/npy.hpp"

using namespace transgesture;

namespace {

const std::string kDir = std::string(TG_TEST_DATA) + "/model/";
constexpr int kB = 3, kT = 7;

std::vector<double> load(const std::string& name) { return read_npy(kDir + name).data; }

ModelConfig tiny() {
  ModelConfig c;
  c.input_dim = 13;
  c.output_dim = 6;
  c.hidden = 8;
  c.gru_layers = 2;
  return c;
}

template <class T>
std::vector<T> cast(const std::vector<double>& v) {
  return std::vector<T>(v.begin(), v.end());
}

template <class T>
Model<T> golden_model() {
  Model<T> m(tiny());
  auto p = load("params.npy");
  EXPECT_EQ(p.size(), m.num_params());
  std::copy(p.begin(), p.end(), m.data());
  return m;
}

std::vector<uint8_t> mask_of(const std::string& tag) {
  std::vector<uint8_t> mask(kB * kT, tag == "teacher" ? 1 : 0);
  if (tag == "sched") {
    auto m = load("sched_mask.npy");  // [T, B], the same t-major order as ours
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = m[i] > 0.5;
  }
  return mask;
}

void expect_close(const std::vector<double>& want, const double* got, size_t n, double tol,
                  const std::string& what) {
  ASSERT_EQ(want.size(), n) << what << ": golden file has the wrong size";
  double worst = 0;
  size_t at = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    const double d = std::abs(want[i] - got[i]);
    if (d > worst) worst = d, at = i;
  }
  EXPECT_LE(worst, tol) << what << ": worst difference at element " << at << " (want "
                        << want[at] << ", got " << got[at] << ")";
}

template <class T>
void check_mode(const std::string& tag, double tol, bool stepwise) {
  auto m = golden_model<T>();
  const auto x = cast<T>(load("x.npy")), y = cast<T>(load("y.npy"));
  const auto mask = mask_of(tag);
  nn::LossWeights w;  // 1, 2, 5 as in the script
  m.zero_grad();
  const auto terms = m.forward_backward_masked(x.data(), y.data(), kB, kT, mask.data(), w,
                                               stepwise);
  const double got_terms[5] = {terms.total, terms.mse, terms.vel, terms.mean, terms.var};
  expect_close(load(tag + "_loss.npy"), got_terms, 5, tol, tag + " loss terms");
  std::vector<double> grad(m.grad(), m.grad() + m.num_params());
  expect_close(load(tag + "_grad.npy"), grad.data(), grad.size(), tol, tag + " gradients");
  std::vector<T> pred(kB * kT * 6);
  m.loss_only(x.data(), y.data(), kB, kT, mask.data(), w, pred.data());
  std::vector<double> p(pred.begin(), pred.end());
  expect_close(load(tag + "_pred.npy"), p.data(), p.size(), tol, tag + " predictions");
}

}  // namespace

TEST(ModelParity, NamesAndShapesMatchPyTorchStateDict) {
  Model<float> m(tiny());
  std::ifstream f(kDir + "names.txt");
  ASSERT_TRUE(f) << "missing names.txt";
  std::string line;
  size_t i = 0;
  auto params = m.params();
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    std::string name;
    ss >> name;
    std::vector<int> shape;
    for (int s; ss >> s;) shape.push_back(s);
    ASSERT_LT(i, params.size());
    EXPECT_EQ(params[i].name, name);
    EXPECT_EQ(params[i].shape, shape) << name;
    ++i;
  }
  EXPECT_EQ(i, params.size());
}

TEST(ModelParity, FloatModelFeedbackMatchesTorch) { check_mode<float>("model", 1e-5, false); }
TEST(ModelParity, FloatTeacherMatchesTorch) { check_mode<float>("teacher", 1e-5, false); }
TEST(ModelParity, FloatTeacherStepwiseMatchesTorch) { check_mode<float>("teacher", 1e-5, true); }
TEST(ModelParity, FloatScheduledMaskMatchesTorch) { check_mode<float>("sched", 1e-5, false); }
TEST(ModelParity, DoubleModelFeedbackMatchesTorch) { check_mode<double>("model", 1e-10, false); }
TEST(ModelParity, DoubleTeacherMatchesTorch) { check_mode<double>("teacher", 1e-10, false); }
TEST(ModelParity, DoubleScheduledMaskMatchesTorch) { check_mode<double>("sched", 1e-10, false); }

TEST(ModelParity, TwoAdamStepsMatchTorch) {
  auto m = golden_model<float>();
  const auto x = cast<float>(load("x.npy")), y = cast<float>(load("y.npy"));
  const auto mask = mask_of("model");
  nn::AdamConfig cfg;
  nn::AdamState st;
  for (int s = 0; s < 2; ++s) {
    m.zero_grad();
    m.forward_backward_masked(x.data(), y.data(), kB, kT, mask.data(), nn::LossWeights{});
    nn::adam_step(cfg, st, m.num_params(), m.data(), m.grad());
  }
  EXPECT_EQ(st.step, 2);
  std::vector<double> p(m.data(), m.data() + m.num_params());
  const auto want = load("adam2.npy"), before = load("params.npy");
  expect_close(want, p.data(), p.size(), 1e-6, "parameters after two Adam steps");
  double moved = 0;  // the steps must really have changed the weights (about 2 * lr)
  for (size_t i = 0; i < want.size(); ++i) moved = std::max(moved, std::abs(want[i] - before[i]));
  EXPECT_GT(moved, 1e-3);
}

TEST(ModelParity, FreeRunningInferenceMatchesTorchModelFeedback) {
  auto m = golden_model<float>();
  const auto x = cast<float>(load("x.npy"));
  const auto want = load("model_pred.npy");
  for (int b = 0; b < kB; ++b) {
    auto out = m.run(x.data() + b * kT * 13, kT);
    std::vector<double> got(out.begin(), out.end());
    std::vector<double> w(want.begin() + b * kT * 6, want.begin() + (b + 1) * kT * 6);
    expect_close(w, got.data(), got.size(), 1e-5, "run() of sequence " + std::to_string(b));
  }
}
