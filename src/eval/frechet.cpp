#include "eval/frechet.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "transgesture/error.hpp"

namespace transgesture {

namespace {
void check_samples(const FrameMatrix& x, const char* where) {
  if (x.rows() < 2) fail(where, "need at least 2 samples for a covariance, got " + std::to_string(x.rows()));
  if (x.cols() < 1) fail(where, "samples have no dimensions");
  if (!x.allFinite()) fail(where, "samples contain NaN or infinite values");
}
}  // namespace

Gaussian fit_gaussian(const FrameMatrix& x, const char* where) {
  check_samples(x, where);
  Gaussian g;
  g.mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd centred = x.rowwise() - g.mean.transpose();
  g.cov = centred.transpose() * centred / static_cast<double>(x.rows() - 1);
  return g;
}

namespace {

// Symmetric square root V diag(sqrt(max(w, 0))) V^T.
Eigen::MatrixXd sym_sqrt(const Eigen::MatrixXd& s) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s);
  if (es.info() != Eigen::Success) fail("frechet", "eigendecomposition did not converge");
  const Eigen::VectorXd r = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * r.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

double trace_sqrt_product(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::MatrixXd ra = sym_sqrt(a);
  Eigen::MatrixXd m = ra * b * ra;
  m = 0.5 * (m + m.transpose());  // symmetric up to rounding; make it exactly so
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) fail("frechet", "eigendecomposition did not converge");
  return es.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
}

double frechet_distance(const Gaussian& a, const Gaussian& b) {
  if (a.mean.size() != b.mean.size())
    fail("frechet", "feature sets differ in dimension (" + std::to_string(a.mean.size()) + " vs " +
                        std::to_string(b.mean.size()) + ")");
  const double d2 = (a.mean - b.mean).squaredNorm();
  return std::max(0.0, d2 + a.cov.trace() + b.cov.trace() - 2.0 * trace_sqrt_product(a.cov, b.cov));
}

double frechet_distance(const FrameMatrix& a, const FrameMatrix& b, FrechetRoute route) {
  const double d = static_cast<double>(a.cols());
  const double na = static_cast<double>(a.rows()), nb = static_cast<double>(b.rows());
  if (route == FrechetRoute::kAuto)
    route = na * nb * d + std::pow(std::min(na, nb), 3) < 2 * d * d * d ? FrechetRoute::kSamples : FrechetRoute::kCovariance;
  if (route == FrechetRoute::kCovariance || a.cols() != b.cols())
    return frechet_distance(fit_gaussian(a, "frechet: first set"), fit_gaussian(b, "frechet: second set"));
  check_samples(a, "frechet: first set");
  check_samples(b, "frechet: second set");
  const Eigen::RowVectorXd ma = a.colwise().mean(), mb = b.colwise().mean();
  const Eigen::MatrixXd xa = a.rowwise() - ma, xb = b.rowwise() - mb;
  const Eigen::MatrixXd m = xa * xb.transpose() / std::sqrt((na - 1) * (nb - 1));  // [na, nb]
  Eigen::BDCSVD<Eigen::MatrixXd> svd(m);
  const double tr_a = xa.squaredNorm() / (na - 1), tr_b = xb.squaredNorm() / (nb - 1);
  return std::max(0.0, (ma - mb).squaredNorm() + tr_a + tr_b - 2.0 * svd.singularValues().sum());
}

}  // namespace transgesture
