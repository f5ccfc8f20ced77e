// Kernel checks in double: finite differences for Linear, LayerNorm, a GRU over several steps,
// tanh and each loss term; hand-computed loss values and Adam steps.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "nn/nn.hpp"
#include "transgesture/error.hpp"
#include "fd_check.hpp"

using namespace transgesture::nn;
using namespace transgesture::nn::test;

TEST(NnGrad, Linear) {
  std::mt19937_64 rng(1);
  const int n = 3, in = 4, out = 5;
  Vec x = randn(n * in, rng), w = randn(out * in, rng), b = randn(out, rng), r = randn(n * out, rng);
  Vec y(n * out);
  auto f = [&] {
    linear_forward(n, in, out, x.data(), w.data(), b.data(), y.data());
    return dot(r, y);
  };
  Vec dx(n * in), dw(out * in, 0), db(out, 0);
  linear_backward_input(n, in, out, r.data(), w.data(), dx.data(), false);
  linear_backward_params(n, in, out, x.data(), r.data(), dw.data(), db.data());
  expect_fd(x, dx, f, "dx");
  expect_fd(w, dw, f, "dW");
  expect_fd(b, db, f, "db");
  // Hand-computed: one row, y = W x + b.
  double x1[2] = {1, 2}, w1[2] = {3, -1}, b1[1] = {0.5}, y1[1];
  linear_forward(1, 2, 1, x1, w1, b1, y1);
  EXPECT_DOUBLE_EQ(y1[0], 1.5);
}

TEST(NnGrad, LayerNorm) {
  std::mt19937_64 rng(2);
  const int n = 3, h = 6;
  Vec x = randn(n * h, rng, 2.0), g = randn(h, rng), b = randn(h, rng), r = randn(n * h, rng);
  Vec xhat(n * h), rstd(n), y(n * h);
  auto f = [&] {
    layernorm_forward(n, h, x.data(), g.data(), b.data(), xhat.data(), rstd.data(), y.data());
    return dot(r, y);
  };
  f();
  Vec dx(n * h), dg(h, 0), dbeta(h, 0);
  layernorm_backward_input(n, h, r.data(), g.data(), xhat.data(), rstd.data(), dx.data());
  layernorm_backward_params(n, h, r.data(), xhat.data(), dg.data(), dbeta.data());
  expect_fd(x, dx, f, "dx");
  expect_fd(g, dg, f, "dgamma");
  expect_fd(b, dbeta, f, "dbeta");
  // Hand-computed: [1, 3] has mean 2, biased variance 1 -> [-1, 1] / sqrt(1 + eps).
  double x2[2] = {1, 3}, g2[2] = {1, 1}, b2[2] = {0, 0}, xh2[2], rs2[1], y2[2];
  layernorm_forward(1, 2, x2, g2, b2, xh2, rs2, y2);
  EXPECT_NEAR(y2[0], -1 / std::sqrt(1 + 1e-5), 1e-12);
  EXPECT_NEAR(y2[1], 1 / std::sqrt(1 + 1e-5), 1e-12);
}

// A GRU layer over `steps` steps built from the kernels exactly as the model uses them.
TEST(NnGrad, GruOverSeveralSteps) {
  std::mt19937_64 rng(3);
  const int n = 2, h = 3, steps = 4;
  Vec x = randn(steps * n * h, rng), h0 = randn(n * h, rng, 0.5);
  Vec wih = randn(3 * h * h, rng, 0.5), whh = randn(3 * h * h, rng, 0.5);
  Vec bih = randn(3 * h, rng, 0.5), bhh = randn(3 * h, rng, 0.5), r = randn(steps * n * h, rng);
  Vec gi(steps * n * 3 * h), gh(steps * n * 3 * h), gates(steps * n * 3 * h), ghn(steps * n * h);
  Vec hs((steps + 1) * n * h);
  auto f = [&] {
    std::copy(h0.begin(), h0.end(), hs.begin());
    linear_forward(steps * n, h, 3 * h, x.data(), wih.data(), bih.data(), gi.data());
    for (int t = 0; t < steps; ++t) {
      linear_forward(n, h, 3 * h, &hs[t * n * h], whh.data(), bhh.data(), &gh[t * n * 3 * h]);
      gru_cell_forward(n, h, &gi[t * n * 3 * h], &gh[t * n * 3 * h], &hs[t * n * h],
                       &gates[t * n * 3 * h], &ghn[t * n * h], &hs[(t + 1) * n * h]);
    }
    return dot(r, Vec(hs.begin() + n * h, hs.end()));
  };
  f();
  Vec dgi(steps * n * 3 * h), dgh(steps * n * 3 * h), carry(n * h, 0), dh(n * h);
  for (int t = steps - 1; t >= 0; --t) {
    for (int i = 0; i < n * h; ++i) dh[i] = r[t * n * h + i] + carry[i];
    gru_cell_backward(n, h, dh.data(), &hs[t * n * h], &gates[t * n * 3 * h], &ghn[t * n * h],
                      &dgi[t * n * 3 * h], &dgh[t * n * 3 * h], carry.data());
    linear_backward_input(n, h, 3 * h, &dgh[t * n * 3 * h], whh.data(), carry.data(), true);
  }
  Vec dx(steps * n * h), dwih(3 * h * h, 0), dwhh(3 * h * h, 0), dbih(3 * h, 0), dbhh(3 * h, 0);
  linear_backward_input(steps * n, h, 3 * h, dgi.data(), wih.data(), dx.data(), false);
  linear_backward_params(steps * n, h, 3 * h, x.data(), dgi.data(), dwih.data(), dbih.data());
  linear_backward_params(steps * n, h, 3 * h, hs.data(), dgh.data(), dwhh.data(), dbhh.data());
  expect_fd(x, dx, f, "dx");
  expect_fd(h0, carry, f, "dh0");
  expect_fd(wih, dwih, f, "dW_ih");
  expect_fd(whh, dwhh, f, "dW_hh");
  expect_fd(bih, dbih, f, "db_ih");
  expect_fd(bhh, dbhh, f, "db_hh");
}

TEST(NnGrad, GruCellHandComputed) {
  // All pre-activations 0: r = z = 0.5, n = tanh(0) = 0, h' = 0.5 * hprev.
  double gi[3] = {0, 0, 0}, gh[3] = {0, 0, 0}, hp[1] = {0.8}, gates[3], ghn[1], hn[1];
  gru_cell_forward(1, 1, gi, gh, hp, gates, ghn, hn);
  EXPECT_DOUBLE_EQ(gates[0], 0.5);
  EXPECT_DOUBLE_EQ(gates[1], 0.5);
  EXPECT_DOUBLE_EQ(hn[0], 0.4);
  // n uses r * (W_hn h + b_hn): gh_n = 2, r = 0.5 -> n = tanh(1).
  double gh2[3] = {0, 0, 2};
  gru_cell_forward(1, 1, gi, gh2, hp, gates, ghn, hn);
  EXPECT_NEAR(gates[2], std::tanh(1.0), 1e-15);
}

TEST(NnGrad, Tanh) {
  std::mt19937_64 rng(4);
  Vec x = randn(7, rng), r = randn(7, rng), y(7), dx(7);
  auto f = [&] {
    tanh_forward(x.size(), x.data(), y.data());
    return dot(r, y);
  };
  f();
  tanh_backward(x.size(), y.data(), r.data(), dx.data());
  expect_fd(x, dx, f, "dx");
}

TEST(NnGrad, EachLossTerm) {
  std::mt19937_64 rng(5);
  const int steps = 5, batch = 2, dim = 3;
  Vec pred = randn(steps * batch * dim, rng), target = randn(steps * batch * dim, rng);
  const auto scale = LossScale::of(batch, steps, dim);
  for (LossWeights w : {LossWeights{0, 0, 0}, LossWeights{1, 0, 0}, LossWeights{0, 1, 0},
                        LossWeights{0, 0, 1}, LossWeights{1, 2, 5}}) {
    auto f = [&] {
      auto s = loss_forward_backward<double>(steps, batch, dim, pred.data(), target.data(), w,
                                             scale, nullptr);
      return finish_loss(s, w, scale).total;
    };
    Vec g(pred.size());
    loss_forward_backward<double>(steps, batch, dim, pred.data(), target.data(), w, scale,
                                  g.data());
    expect_fd(pred, g, f, "dpred");
  }
}

TEST(NnLoss, HandComputedTerms) {
  // One sequence, one dim: pred 0,1,2 vs target 0: mse 5/3, vel 1, mean 1, unbiased var 1.
  double pred[3] = {0, 1, 2}, target[3] = {0, 0, 0};
  LossWeights w;
  const auto scale = LossScale::of(1, 3, 1);
  auto t = finish_loss(loss_forward_backward<double>(3, 1, 1, pred, target, w, scale, nullptr),
                       w, scale);
  EXPECT_NEAR(t.mse, 5.0 / 3, 1e-12);
  EXPECT_NEAR(t.vel, 1.0, 1e-12);
  EXPECT_NEAR(t.mean, 1.0, 1e-12);
  EXPECT_NEAR(t.var, 1.0, 1e-12);
  EXPECT_NEAR(t.total, 5.0 / 3 + 1 + 2 + 5, 1e-12);
  EXPECT_THROW(LossScale::of(1, 1, 1), transgesture::Error);
  EXPECT_THROW((LossWeights{-1, 0, 0}.Validate()), transgesture::Error);
}

TEST(NnAdam, TwoHandComputedSteps) {
  AdamConfig cfg;
  AdamState st;
  float p[1] = {1.0f};
  const float g1[1] = {0.5f}, g2[1] = {-0.25f};
  adam_step(cfg, st, 1, p, g1);
  // First step: mhat = g, vhat = g^2, so the update is lr * g / (|g| + eps).
  EXPECT_NEAR(p[0], 1.0 - 1e-3 * 0.5 / (0.5 + 1e-8), 1e-7);
  adam_step(cfg, st, 1, p, g2);
  const double m = 0.9 * 0.05 + 0.1 * -0.25, v = 0.999 * 0.00025 + 0.001 * 0.0625;
  const double mhat = m / (1 - 0.81), vhat = v / (1 - 0.999 * 0.999);
  EXPECT_NEAR(p[0], 1.0 - 1e-3 * 0.5 / (0.5 + 1e-8) - 1e-3 * mhat / (std::sqrt(vhat) + 1e-8), 1e-7);
  EXPECT_EQ(st.step, 2);
  AdamState bad;
  bad.m.assign(3, 0);
  EXPECT_THROW(adam_step(cfg, bad, 1, p, g1), transgesture::Error);
}
