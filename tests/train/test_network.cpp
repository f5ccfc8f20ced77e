// Whole-model checks: finite-difference gradients in double in every feedback mode, learning
// on a tiny synthetic problem, streaming step == run, determinism, init and config errors.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "train/network.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;

namespace {

ModelConfig small(int in, int d, int h) {
  ModelConfig c;
  c.input_dim = in;
  c.output_dim = d;
  c.hidden = h;
  return c;
}

template <class T>
std::vector<T> randn(size_t n, uint64_t seed, double s) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0, s);
  std::vector<T> v(n);
  for (auto& x : v) x = T(nd(rng));
  return v;
}

void check_model_gradient(const std::vector<uint8_t>& mask, bool stepwise) {
  const int B = 2, T = 4;
  Model<double> m(small(3, 2, 4));
  m.init(11);
  auto x = randn<double>(B * T * 3, 1, 1.0), y = randn<double>(B * T * 2, 2, 0.5);
  nn::LossWeights w;
  m.zero_grad();
  m.forward_backward_masked(x.data(), y.data(), B, T, mask.data(), w, stepwise);
  std::vector<double> g(m.grad(), m.grad() + m.num_params());
  double* p = m.data();
  for (size_t i = 0; i < m.num_params(); ++i) {
    const double keep = p[i], h = 1e-6;
    p[i] = keep + h;
    const double fp = m.loss_only(x.data(), y.data(), B, T, mask.data(), w).total;
    p[i] = keep - h;
    const double fm = m.loss_only(x.data(), y.data(), B, T, mask.data(), w).total;
    p[i] = keep;
    const double num = (fp - fm) / (2 * h);
    ASSERT_NEAR(g[i], num, 1e-6 * (1 + std::abs(num))) << "parameter element " << i;
  }
}

}  // namespace

TEST(ModelGrad, ModelFeedback) { check_model_gradient(std::vector<uint8_t>(8, 0), false); }
TEST(ModelGrad, TeacherSequencePath) { check_model_gradient(std::vector<uint8_t>(8, 1), false); }
TEST(ModelGrad, TeacherStepwisePath) { check_model_gradient(std::vector<uint8_t>(8, 1), true); }
TEST(ModelGrad, ScheduledFixedMask) {
  check_model_gradient({0, 1, 1, 0, 0, 1, 1, 0}, false);
}

TEST(Model, LearnsTinyProblemWellBelowMeanPose) {
  // y_t = 0.5 tanh(M x_t) smoothed over time: learnable from the audio side.
  const int B = 8, T = 24, in = 3, D = 2;
  Model<float> m(small(in, D, 16));
  m.init(3);
  auto x = randn<float>(B * T * in, 4, 1.0);
  std::vector<float> y(B * T * D);
  const float M[D][in] = {{1.0f, -0.5f, 0.3f}, {-0.4f, 0.8f, 0.6f}};
  for (int b = 0; b < B; ++b)
    for (int d = 0; d < D; ++d) {
      float s = 0;
      for (int t = 0; t < T; ++t) {
        float a = 0;
        for (int k = 0; k < in; ++k) a += M[d][k] * x[(b * T + t) * in + k];
        s = 0.5f * s + 0.5f * a;
        y[(b * T + t) * D + d] = 0.5f * std::tanh(s);
      }
    }
  nn::LossWeights w;
  // Mean-pose baseline: predicting 0 everywhere (loss wants time-major [T, B, D]).
  std::vector<float> zeros(y.size(), 0.0f), ytm(y.size());
  for (int b = 0; b < B; ++b)
    for (int t = 0; t < T; ++t)
      std::copy_n(y.data() + (b * T + t) * D, D, ytm.data() + (t * B + b) * D);
  const auto scale = nn::LossScale::of(B, T, D);
  const double baseline = nn::finish_loss(
      nn::loss_forward_backward<float>(T, B, D, zeros.data(), ytm.data(), w, scale, nullptr), w,
      scale).total;
  nn::AdamConfig adam;
  adam.lr = 1e-2;
  nn::AdamState st;
  std::mt19937_64 rng(5);
  double last = 0;
  for (int s = 0; s < 300; ++s) {
    m.zero_grad();
    last = m.forward_backward(x.data(), y.data(), B, T, Feedback::model, w, 0, rng).total;
    nn::adam_step(adam, st, m.num_params(), m.data(), m.grad());
  }
  EXPECT_LT(last, 0.2 * baseline) << "baseline " << baseline;
}

TEST(Model, BatchedStepEqualsRunPerSequence) {
  const int B = 3, T = 6;
  Model<float> m(small(4, 3, 8));
  m.init(9);
  auto x = randn<float>(B * T * 4, 6, 1.0);
  StreamState<float> st(m.config(), B);
  StepWorkspace<float> ws(m.config(), B);
  std::vector<float> frame(B * 4), out(B * 3);
  std::vector<std::vector<float>> runs;
  for (int b = 0; b < B; ++b) runs.push_back(m.run(x.data() + b * T * 4, T));
  for (int t = 0; t < T; ++t) {
    for (int b = 0; b < B; ++b)
      std::copy_n(x.data() + (b * T + t) * 4, 4, frame.data() + b * 4);
    m.step(frame.data(), st, ws, out.data());
    for (int b = 0; b < B; ++b)
      for (int d = 0; d < 3; ++d) EXPECT_NEAR(out[b * 3 + d], runs[b][t * 3 + d], 1e-6);
  }
  StreamState<float> other(m.config(), 2);
  EXPECT_THROW(m.step(frame.data(), other, ws, out.data()), Error);
}

TEST(Model, SameSeedAndThreadsGiveSameGradients) {
  const int B = 4, T = 5;
  auto x = randn<float>(B * T * 13, 7, 1.0), y = randn<float>(B * T * 6, 8, 0.5);
  std::vector<std::vector<float>> grads;
  for (int threads : {2, 2, 1}) {
    Model<float> m(small(13, 6, 8));
    m.init(42);
    m.set_threads(threads);
    std::mt19937_64 rng(1);
    m.forward_backward(x.data(), y.data(), B, T, Feedback::scheduled, nn::LossWeights{}, 0.5, rng);
    grads.emplace_back(m.grad(), m.grad() + m.num_params());
  }
  EXPECT_EQ(grads[0], grads[1]);  // bitwise
  for (size_t i = 0; i < grads[0].size(); ++i) EXPECT_NEAR(grads[0][i], grads[2][i], 1e-5);
}

TEST(Model, InitFollowsPyTorchDefaults) {
  Model<float> a(small(13, 54, 32)), b(small(13, 54, 32));
  a.init(1);
  b.init(1);
  EXPECT_TRUE(std::equal(a.data(), a.data() + a.num_params(), b.data()));
  b.init(2);
  EXPECT_FALSE(std::equal(a.data(), a.data() + a.num_params(), b.data()));
  for (const auto& p : a.params()) {
    float lo = 1e9, hi = -1e9;
    for (size_t i = 0; i < p.size; ++i) lo = std::min(lo, p.data[i]), hi = std::max(hi, p.data[i]);
    if (p.name.find(".ln_") != std::string::npos) {
      const float want = p.name.ends_with(".weight") ? 1.0f : 0.0f;
      EXPECT_EQ(lo, want) << p.name;
      EXPECT_EQ(hi, want) << p.name;
      continue;
    }
    const bool gru = p.name.find(".gru.") != std::string::npos;
    const int fan_in = gru ? 32 : (p.name.starts_with("enc.fc_in") ? 13
                                   : p.name.starts_with("pre.fc_in") ? 54 : 32);
    const double bound = 1 / std::sqrt(double(fan_in));
    EXPECT_LE(hi, bound) << p.name;
    EXPECT_GE(lo, -bound) << p.name;
    if (p.size > 100) {
      EXPECT_GT(hi - lo, bound) << p.name << " should fill its range";
    }
  }
}

TEST(Model, FeedbackMasks) {
  std::mt19937_64 rng(3);
  auto zero = make_feedback_mask(Feedback::model, 4, 50, 0.9, rng);
  auto one = make_feedback_mask(Feedback::teacher, 4, 50, 0.1, rng);
  auto half = make_feedback_mask(Feedback::scheduled, 4, 50, 0.5, rng);
  EXPECT_EQ(std::count(zero.begin(), zero.end(), 1), 0);
  EXPECT_EQ(std::count(one.begin(), one.end(), 1), 200);
  const auto ones = std::count(half.begin(), half.end(), 1);
  EXPECT_GT(ones, 60);
  EXPECT_LT(ones, 140);
  EXPECT_THROW(make_feedback_mask(Feedback::scheduled, 1, 2, 1.5, rng), Error);
  EXPECT_EQ(parse_feedback("teacher"), Feedback::teacher);
  EXPECT_THROW(parse_feedback("free"), Error);
}

TEST(Model, ConfigValidationAndJson) {
  ModelConfig c;
  c.hidden = 0;
  try {
    c.Validate();
    FAIL() << "hidden = 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.hidden"), std::string::npos) << e.what();
  }
  ModelConfig d = small(5, 6, 7);
  nlohmann::json j = d;
  ModelConfig back = j.get<ModelConfig>();
  EXPECT_EQ(back.input_dim, 5);
  EXPECT_EQ(back.output_dim, 6);
  EXPECT_EQ(back.hidden, 7);
  EXPECT_THROW(nlohmann::json({{"hidden", "big"}}).get<ModelConfig>(), Error);
  EXPECT_THROW(Model<float>{c}, Error);
}
