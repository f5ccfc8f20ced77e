#include "eval/beats.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "transgesture/error.hpp"

namespace transgesture {

void BeatConfig::Validate() const {
  if (!(sigma > 0) || !std::isfinite(sigma)) fail("BeatConfig.sigma", "must be a positive number of seconds");
  if (order < 1) fail("BeatConfig.order", "must be at least 1 frame");
  if (!(threshold >= 0) || !std::isfinite(threshold)) fail("BeatConfig.threshold", "must be a number >= 0");
}

std::vector<int64_t> speed_minima(const std::vector<double>& v, int order, double threshold) {
  std::vector<int64_t> out;
  const int64_t n = static_cast<int64_t>(v.size());
  for (int64_t t = 0; t < n; ++t) {
    if (!(v[t] > threshold)) continue;
    bool minimum = true;
    for (int k = 1; k <= order && minimum; ++k)
      minimum = v[t] < v[std::max<int64_t>(0, t - k)] && v[t] < v[std::min(n - 1, t + k)];
    if (minimum) out.push_back(t);
  }
  return out;
}

double beat_alignment(const std::vector<double>& audio, const std::vector<double>& motion, double sigma) {
  if (audio.empty()) fail("beat consistency", "no audio beats");
  if (motion.empty()) return 0.0;
  std::vector<double> m = motion;
  std::sort(m.begin(), m.end());
  double sum = 0;
  for (double a : audio) {
    const auto it = std::lower_bound(m.begin(), m.end(), a);
    double d = std::numeric_limits<double>::infinity();
    if (it != m.end()) d = *it - a;
    if (it != m.begin()) d = std::min(d, a - *(it - 1));
    sum += std::exp(-d * d / (2 * sigma * sigma));
  }
  return sum / static_cast<double>(audio.size());
}

std::vector<double> joint_speed(const FrameMatrix& p, Eigen::Index j, double fps) {
  const Eigen::Index n = p.rows();
  std::vector<double> v(n, 0.0);
  if (n < 2) return v;
  auto at = [&](Eigen::Index t) { return p.block<1, 3>(t, 3 * j); };
  v[0] = (at(1) - at(0)).norm() * fps;
  v[n - 1] = (at(n - 1) - at(n - 2)).norm() * fps;
  for (Eigen::Index t = 1; t + 1 < n; ++t) v[t] = (at(t + 1) - at(t - 1)).norm() * fps / 2;
  return v;
}

std::vector<double> mean_joint_speeds(const std::vector<FrameMatrix>& clips, double fps) {
  if (clips.empty()) fail("beat consistency", "no clips");
  const Eigen::Index joints = clips[0].cols() / 3;
  std::vector<double> sum(joints, 0.0);
  double n = 0;
  for (const FrameMatrix& c : clips) {
    for (Eigen::Index j = 0; j < joints; ++j)
      for (double s : joint_speed(c, j, fps)) sum[j] += s;
    n += static_cast<double>(c.rows());
  }
  for (double& s : sum) s /= n;
  return sum;
}

double beat_consistency(const FrameMatrix& p, double fps, const std::vector<double>& audio, const BeatConfig& c,
                        const std::vector<double>* ref_speed) {
  c.Validate();
  const Eigen::Index joints = p.cols() / 3;
  if (joints < 1 || p.rows() < 3) fail("beat consistency", "need at least 3 frames of at least one joint");
  const std::vector<double> own = ref_speed ? std::vector<double>{} : mean_joint_speeds({p}, fps);
  const std::vector<double>& ref = ref_speed ? *ref_speed : own;
  if (static_cast<Eigen::Index>(ref.size()) != joints) fail("beat consistency", "reference speeds do not fit the joints");
  double total = 0;
  std::vector<double> times;
  for (Eigen::Index j = 0; j < joints; ++j) {
    const std::vector<double> speed = joint_speed(p, j, fps);
    times.clear();
    for (int64_t t : speed_minima(speed, c.order, c.threshold * ref[j])) times.push_back(static_cast<double>(t) / fps);
    total += beat_alignment(audio, times, c.sigma);
  }
  return total / static_cast<double>(joints);
}

double l1_diversity(const FrameMatrix& p) {
  if (p.rows() < 1) fail("l1 diversity", "no frames");
  const Eigen::RowVectorXd mean = p.colwise().mean();
  return (p.rowwise() - mean).cwiseAbs().sum() / static_cast<double>(p.rows());
}

namespace {

// Centred non-constant columns of x.
Eigen::MatrixXd centred_varying(const FrameMatrix& x) {
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd c = x.rowwise() - mean;
  std::vector<Eigen::Index> keep;
  const double n = static_cast<double>(x.rows());
  for (Eigen::Index k = 0; k < x.cols(); ++k)
    if (std::sqrt(c.col(k).squaredNorm() / n) > 1e-8) keep.push_back(k);
  Eigen::MatrixXd out(x.rows(), static_cast<Eigen::Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) out.col(i) = c.col(keep[i]);
  return out;
}

// Symmetric inverse square root with a relative ridge.
Eigen::MatrixXd inv_sqrt(const Eigen::MatrixXd& s) {
  const double ridge = 1e-8 * s.trace() / static_cast<double>(s.rows());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s + ridge * Eigen::MatrixXd::Identity(s.rows(), s.cols()));
  const Eigen::VectorXd r = es.eigenvalues().cwiseMax(ridge).cwiseSqrt().cwiseInverse();
  return es.eigenvectors() * r.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

double canonical_correlation(const FrameMatrix& x, const FrameMatrix& y) {
  if (x.rows() != y.rows()) fail("canonical correlation", "frame counts differ");
  if (x.rows() < 3) fail("canonical correlation", "need at least 3 frames");
  if (!x.allFinite() || !y.allFinite()) fail("canonical correlation", "NaN or infinite positions");
  const Eigen::MatrixXd a = centred_varying(x), b = centred_varying(y);
  if (a.cols() == 0 || b.cols() == 0) return 0.0;
  const Eigen::MatrixXd m = inv_sqrt(a.transpose() * a) * (a.transpose() * b) * inv_sqrt(b.transpose() * b);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  return std::min(1.0, svd.singularValues()(0));
}

}  // namespace transgesture
