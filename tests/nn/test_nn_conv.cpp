// Conv1d, ConvTranspose1d, BatchNorm1d (both forms), LeakyReLU and the GENEA L1 motion loss:
// finite-difference gradients in double, and parity with PyTorch (tests/reference/make_fgd_golden.py).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "nn/conv.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"
#include "fd_check.hpp"

using namespace transgesture::nn;
using namespace transgesture::nn::test;

namespace {

Vec golden(const std::string& name) {
  return transgesture::read_npy(std::string(TG_TEST_DATA) + "/fgd/" + name + ".npy").data;
}

void expect_close(const Vec& got, const Vec& want, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], tol * (1 + std::abs(want[i]))) << what << "[" << i << "]";
}

}  // namespace

TEST(NnConv, Conv1dGradients) {
  std::mt19937_64 rng(11);
  for (ConvShape s : {ConvShape{3, 4, 3, 1, 0}, ConvShape{2, 3, 4, 2, 1}}) {
    const int n = 2, len = 9, lout = s.conv_len(len);
    Vec x = randn(n * s.cin * len, rng), w = randn(s.cout * s.cin * s.k, rng), b = randn(s.cout, rng);
    Vec r = randn(n * s.cout * lout, rng), y(r.size()), work(conv1d_workspace(s, len));
    auto f = [&] {
      conv1d_forward(n, len, s, x.data(), w.data(), b.data(), y.data(), work.data());
      return dot(r, y);
    };
    Vec dx(x.size()), dw(w.size(), 0), db(b.size(), 0);
    conv1d_backward_input(n, len, s, r.data(), w.data(), dx.data(), false, work.data());
    conv1d_backward_params(n, len, s, x.data(), r.data(), dw.data(), db.data(), work.data());
    expect_fd(x, dx, f, "conv dx");
    expect_fd(w, dw, f, "conv dW");
    expect_fd(b, db, f, "conv db");
  }
  // Hand-computed: kernel [1, -1] is a backward difference.
  double x1[4] = {1, 4, 9, 16}, w1[2] = {-1, 1}, b1[1] = {0.5}, y1[3], wk[6];
  conv1d_forward(1, 4, ConvShape{1, 1, 2, 1, 0}, x1, w1, b1, y1, wk);
  EXPECT_DOUBLE_EQ(y1[0], 3.5);
  EXPECT_DOUBLE_EQ(y1[2], 7.5);
}

TEST(NnConv, ConvTranspose1dGradients) {
  std::mt19937_64 rng(12);
  for (ConvShape s : {ConvShape{3, 4, 3, 1, 0}, ConvShape{2, 3, 4, 2, 1}}) {
    const int n = 2, len = 5, lout = s.transpose_len(len);
    Vec x = randn(n * s.cin * len, rng), w = randn(s.cin * s.cout * s.k, rng), b = randn(s.cout, rng);
    Vec r = randn(n * s.cout * lout, rng), y(r.size()), work(conv_transpose1d_workspace(s, len));
    auto f = [&] {
      conv_transpose1d_forward(n, len, s, x.data(), w.data(), b.data(), y.data(), work.data());
      return dot(r, y);
    };
    Vec dx(x.size()), dw(w.size(), 0), db(b.size(), 0);
    conv_transpose1d_backward_input(n, len, s, r.data(), w.data(), dx.data(), false, work.data());
    conv_transpose1d_backward_params(n, len, s, x.data(), r.data(), dw.data(), db.data(), work.data());
    expect_fd(x, dx, f, "convT dx");
    expect_fd(w, dw, f, "convT dW");
    expect_fd(b, db, f, "convT db");
  }
}

TEST(NnConv, BatchNormGradientsBothForms) {
  std::mt19937_64 rng(13);
  const int n = 3, c = 2, l = 4;
  Vec x = randn(n * c * l, rng, 2.0), g = randn(c, rng), b = randn(c, rng), r = randn(n * c * l, rng);
  Vec xhat(x.size()), rstd(c), y(x.size()), rm = {0.3, -0.2}, rv = {1.5, 0.7};
  auto f = [&] {
    batchnorm_train_forward(n, c, l, x.data(), g.data(), b.data(), xhat.data(), rstd.data(), y.data(),
                            static_cast<double*>(nullptr), static_cast<double*>(nullptr));
    return dot(r, y);
  };
  f();
  Vec dx(x.size()), dg(c, 0), dbeta(c, 0);
  batchnorm_train_backward_input(n, c, l, r.data(), g.data(), xhat.data(), rstd.data(), dx.data());
  batchnorm_backward_params(n, c, l, r.data(), xhat.data(), dg.data(), dbeta.data());
  expect_fd(x, dx, f, "bn dx");
  expect_fd(g, dg, f, "bn dgamma");
  expect_fd(b, dbeta, f, "bn dbeta");
  auto fe = [&] {
    batchnorm_eval_forward(n, c, l, x.data(), g.data(), b.data(), rm.data(), rv.data(), xhat.data(), y.data());
    return dot(r, y);
  };
  fe();
  Vec dxe(x.size()), dge(c, 0), dbe(c, 0);
  batchnorm_eval_backward_input(n, c, l, r.data(), g.data(), rv.data(), dxe.data());
  batchnorm_backward_params(n, c, l, r.data(), xhat.data(), dge.data(), dbe.data());
  expect_fd(x, dxe, fe, "bn eval dx");
  expect_fd(g, dge, fe, "bn eval dgamma");
  expect_fd(b, dbe, fe, "bn eval dbeta");
  double one[1] = {1}, gg[1] = {1}, bb[1] = {0}, xh[1], rs[1], yy[1];
  EXPECT_THROW(batchnorm_train_forward(1, 1, 1, one, gg, bb, xh, rs, yy, static_cast<double*>(nullptr),
                                       static_cast<double*>(nullptr)),
               transgesture::Error);
}

TEST(NnConv, LeakyReluAndL1Loss) {
  std::mt19937_64 rng(14);
  Vec x = randn(9, rng), r = randn(9, rng), y(9), dx(9);
  auto f = [&] {
    leaky_relu_forward(x.size(), 0.2, x.data(), y.data());
    return dot(r, y);
  };
  f();
  leaky_relu_backward(x.size(), 0.2, y.data(), r.data(), dx.data());
  expect_fd(x, dx, f, "lrelu dx");
  const int batch = 2, frames = 4, dim = 3;
  Vec p = randn(batch * frames * dim, rng), t = randn(p.size(), rng), dp(p.size());
  auto fl = [&] { return l1_motion_loss<double>(batch, frames, dim, p.data(), t.data(), nullptr); };
  l1_motion_loss(batch, frames, dim, p.data(), t.data(), dp.data());
  expect_fd(p, dp, fl, "l1 dpred");
  // Hand-computed: one sample, one dim, pred 0 1 2 vs 0 0 0: mean |e| = 1, mean |Δe| = 1.
  double pr[3] = {0, 1, 2}, tg[3] = {0, 0, 0};
  EXPECT_DOUBLE_EQ(l1_motion_loss<double>(1, 3, 1, pr, tg, nullptr), 2.0);
  EXPECT_THROW(l1_motion_loss<double>(1, 1, 1, pr, tg, nullptr), transgesture::Error);
}

TEST(NnConv, MatchesPyTorch) {
  {
    const ConvShape s{3, 4, 3, 2, 1};
    const int n = 2, len = 9;
    Vec x = golden("conv_x"), w = golden("conv_w"), b = golden("conv_b"), r = golden("conv_r");
    Vec y(r.size()), work(conv1d_workspace(s, len)), dx(x.size()), dw(w.size(), 0), db(b.size(), 0);
    conv1d_forward(n, len, s, x.data(), w.data(), b.data(), y.data(), work.data());
    conv1d_backward_input(n, len, s, r.data(), w.data(), dx.data(), false, work.data());
    conv1d_backward_params(n, len, s, x.data(), r.data(), dw.data(), db.data(), work.data());
    expect_close(y, golden("conv_y"), 1e-12, "conv y");
    expect_close(dx, golden("conv_dx"), 1e-12, "conv dx");
    expect_close(dw, golden("conv_dw"), 1e-12, "conv dw");
    expect_close(db, golden("conv_db"), 1e-12, "conv db");
  }
  {
    const ConvShape s{3, 2, 3, 2, 1};
    const int n = 2, len = 5;
    Vec x = golden("convt_x"), w = golden("convt_w"), b = golden("convt_b"), r = golden("convt_r");
    Vec y(r.size()), work(conv_transpose1d_workspace(s, len)), dx(x.size()), dw(w.size(), 0), db(b.size(), 0);
    ASSERT_EQ(static_cast<size_t>(n * s.cout * s.transpose_len(len)), r.size());
    conv_transpose1d_forward(n, len, s, x.data(), w.data(), b.data(), y.data(), work.data());
    conv_transpose1d_backward_input(n, len, s, r.data(), w.data(), dx.data(), false, work.data());
    conv_transpose1d_backward_params(n, len, s, x.data(), r.data(), dw.data(), db.data(), work.data());
    expect_close(y, golden("convt_y"), 1e-12, "convT y");
    expect_close(dx, golden("convt_dx"), 1e-12, "convT dx");
    expect_close(dw, golden("convt_dw"), 1e-12, "convT dw");
    expect_close(db, golden("convt_db"), 1e-12, "convT db");
  }
  {
    const int n = 4, c = 3, l = 5;
    Vec x = golden("bn_x"), g = golden("bn_g"), b = golden("bn_b"), r = golden("bn_r");
    Vec xhat(x.size()), rstd(c), y(x.size()), rm(c, 0.0), rv(c, 1.0), dx(x.size()), dg(c, 0), db(c, 0);
    batchnorm_train_forward(n, c, l, x.data(), g.data(), b.data(), xhat.data(), rstd.data(), y.data(), rm.data(),
                            rv.data());
    batchnorm_train_backward_input(n, c, l, r.data(), g.data(), xhat.data(), rstd.data(), dx.data());
    batchnorm_backward_params(n, c, l, r.data(), xhat.data(), dg.data(), db.data());
    expect_close(y, golden("bn_y"), 1e-12, "bn y");
    expect_close(dx, golden("bn_dx"), 1e-12, "bn dx");
    expect_close(dg, golden("bn_dg"), 1e-12, "bn dgamma");
    expect_close(db, golden("bn_db"), 1e-12, "bn dbeta");
    expect_close(rm, golden("bn_rm"), 1e-12, "bn running_mean");
    expect_close(rv, golden("bn_rv"), 1e-12, "bn running_var");
    batchnorm_eval_forward(n, c, l, x.data(), g.data(), b.data(), rm.data(), rv.data(), xhat.data(), y.data());
    expect_close(y, golden("bn_yeval"), 1e-12, "bn eval y");
  }
  Vec x = golden("lrelu_x"), y(x.size());
  leaky_relu_forward(x.size(), 0.2, x.data(), y.data());
  expect_close(y, golden("lrelu_y"), 1e-15, "lrelu");
}
