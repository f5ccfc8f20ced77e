// The FGD embedding net against PyTorch (tests/reference/make_fgd_golden.py): names and shapes,
// training-mode features, reconstruction, loss and every parameter gradient, the running
// statistics, inference-mode features and one Adam step; finite differences in double.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "fgd/embedding_net.hpp"
#include "nn/nn.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"

namespace fgd = transgesture::fgd;
using Vec = std::vector<double>;

namespace {

Vec golden(const std::string& name) {
  return transgesture::read_npy(std::string(TG_TEST_DATA) + "/fgd/" + name + ".npy").data;
}

void expect_close(const Vec& got, const Vec& want, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  double worst = 0;
  size_t at = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double e = std::abs(got[i] - want[i]) / (1 + std::abs(want[i]));
    if (e > worst) worst = e, at = i;
  }
  EXPECT_LT(worst, tol) << what << ": worst element " << at << " got " << got[at] << " want " << want[at];
}

}  // namespace

TEST(EmbeddingNet, NamesAndShapesAreTheReferences) {
  fgd::EmbeddingNet<double> net(6, 17);
  std::ifstream in(std::string(TG_TEST_DATA) + "/fgd/net_names.txt");
  std::vector<fgd::TensorInfo> all = net.param_info();
  all.insert(all.end(), net.buffer_info().begin(), net.buffer_info().end());
  std::string line;
  size_t i = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string name;
    ss >> name;
    std::vector<int64_t> shape;
    for (int64_t s; ss >> s;) shape.push_back(s);
    ASSERT_LT(i, all.size());
    EXPECT_EQ(all[i].name, name);
    EXPECT_EQ(all[i].shape, shape) << name;
    ++i;
  }
  EXPECT_EQ(i, all.size());
}

TEST(EmbeddingNet, MatchesPyTorch) {
  const int batch = 5, frames = 17, dim = 6;
  fgd::EmbeddingNet<double> net(dim, frames);
  const Vec p = golden("net_params");
  ASSERT_EQ(p.size(), net.params.size());
  net.params = p;
  const Vec x = golden("net_x");
  Vec feat(batch * fgd::kFeatureDim), recon(x.size()), drecon(x.size());
  net.forward(batch, x.data(), true, feat.data(), recon.data());
  const double loss = transgesture::nn::l1_motion_loss(batch, frames, dim, recon.data(), x.data(), drecon.data());
  net.backward(drecon.data());
  expect_close(feat, golden("net_feat"), 1e-10, "feat");
  expect_close(recon, golden("net_recon"), 1e-10, "recon");
  EXPECT_NEAR(loss, golden("net_loss")[0], 1e-10);
  expect_close(net.grads, golden("net_grad"), 1e-9, "grad");
  expect_close(net.buffers, golden("net_buffers"), 1e-10, "running stats");
  Vec fe(feat.size());
  net.encode(batch, x.data(), fe.data());
  expect_close(fe, golden("net_feat_eval"), 1e-10, "eval feat");
  transgesture::nn::AdamConfig adam{5e-4, 0.5, 0.999, 1e-8};
  transgesture::nn::AdamState st;
  transgesture::nn::adam_step(adam, st, net.params.size(), net.params.data(), net.grads.data());
  // Our Adam keeps its moments in float (as in training), hence a looser tolerance.
  expect_close(net.params, golden("net_adam"), 1e-8, "after Adam");
}

TEST(EmbeddingNet, FiniteDifferences) {
  const int batch = 3, frames = 14, dim = 2;
  fgd::EmbeddingNet<double> net(dim, frames);
  net.init(3);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> nd;
  for (size_t i = 0; i < net.params.size(); ++i)  // BN affine parameters away from 1/0
    if (net.params[i] == 1.0 || net.params[i] == 0.0) net.params[i] += 0.2 * nd(rng);
  Vec x(batch * frames * dim);
  for (double& v : x) v = nd(rng);
  Vec feat(batch * fgd::kFeatureDim), recon(x.size()), r(x.size());
  for (double& v : r) v = nd(rng);
  // A smooth loss (the L1 loss has kinks): sum r·recon.
  auto f = [&] {
    net.forward(batch, x.data(), true, feat.data(), recon.data());
    double s = 0;
    for (size_t i = 0; i < r.size(); ++i) s += r[i] * recon[i];
    return s;
  };
  f();
  std::fill(net.grads.begin(), net.grads.end(), 0.0);
  net.backward(r.data());
  const Vec g = net.grads;
  // Every parameter of the small layers, a sample of the big Linear weights.
  std::uniform_int_distribution<size_t> pick(0, net.params.size() - 1);
  std::vector<size_t> idx;
  for (const auto& t : net.param_info())
    if (t.size <= 200) for (size_t k = 0; k < t.size; ++k) idx.push_back(t.offset + k);
  for (int k = 0; k < 300; ++k) idx.push_back(pick(rng));
  for (size_t i : idx) {
    const double keep = net.params[i], h = 1e-6;
    net.params[i] = keep + h;
    const double fp = f();
    net.params[i] = keep - h;
    const double fm = f();
    net.params[i] = keep;
    const double num = (fp - fm) / (2 * h);
    EXPECT_NEAR(g[i], num, 1e-5 * (1 + std::abs(num))) << "param " << i;
  }
}

TEST(EmbeddingNet, RejectsBadShapes) {
  EXPECT_THROW(fgd::EmbeddingNet<float>(0, 30), transgesture::Error);
  EXPECT_THROW(fgd::EmbeddingNet<float>(6, 13), transgesture::Error);
  fgd::EmbeddingNet<float> net(3, 30);
  std::vector<float> d(30 * 3);
  EXPECT_THROW(net.backward(d.data()), transgesture::Error);
}
