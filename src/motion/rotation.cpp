// Rotation conversions. Euler extraction uses atan2 on matrix entries (stable everywhere but
// exactly at gimbal lock, handled separately); matrix -> rotation vector goes through Eigen's
// quaternion (Shepperd's method), which stays accurate near 0 and near π.
#include "motion/rotation.hpp"

#include <cctype>
#include <cmath>
#include <numbers>
#include <string>

#include "transgesture/error.hpp"

namespace transgesture {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix3d skew(const Eigen::Vector3d& r) {
  Eigen::Matrix3d k;
  k << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return k;
}
}  // namespace

EulerOrder euler_order(const char* name) {
  const std::string s(name);
  EulerOrder o{};
  bool ok = s.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(s[i])));
    if (c < 'X' || c > 'Z') ok = false;
    else o[i] = c - 'X';
  }
  if (!ok || o[0] == o[1] || o[1] == o[2] || o[0] == o[2])
    fail("euler order '" + s + "'", "expected three different axes such as ZXY");
  return o;
}

Eigen::Matrix3d axis_rotation(int axis, double radians) {
  return Eigen::AngleAxisd(radians, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& degrees, const EulerOrder& order) {
  return axis_rotation(order[0], degrees[0] * kDeg) * axis_rotation(order[1], degrees[1] * kDeg) *
         axis_rotation(order[2], degrees[2] * kDeg);
}

Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& r, const EulerOrder& order) {
  const int i = order[0], j = order[1], k = order[2];
  // Cyclic orders (XYZ, YZX, ZXY) and their reverses differ only in signs.
  const double s = (j == (i + 1) % 3) ? 1.0 : -1.0;
  const double cos_b = std::hypot(r(i, i), r(i, j));
  const double b = std::atan2(s * r(i, k), cos_b);
  // Near gimbal lock the first angle is ill-conditioned, so the last one is taken from the
  // residual rotation R_j(b)ᵀ·R_i(a)ᵀ·R: whatever error a has, c compensates for it.
  const double a = cos_b > 1e-12 ? std::atan2(-s * r(j, k), r(k, k)) : 0.0;
  const Eigen::Matrix3d n = axis_rotation(j, b).transpose() * axis_rotation(i, a).transpose() * r;
  const int u = (k + 1) % 3, v = (k + 2) % 3;
  const double c = std::atan2(n(v, u), n(u, u));
  return Eigen::Vector3d(a, b, c) / kDeg;
}

Eigen::Matrix3d expmap_to_matrix(const Eigen::Vector3d& r) {
  const double t2 = r.squaredNorm(), t = std::sqrt(t2);
  double a, b;  // sin(t)/t and (1 - cos t)/t^2, by Taylor series near 0
  if (t < 1e-4) {
    a = 1 - t2 / 6;
    b = 0.5 - t2 / 24;
  } else {
    a = std::sin(t) / t;
    const double h = std::sin(t / 2) / t;
    b = 2 * h * h;
  }
  const Eigen::Matrix3d k = skew(r);
  return Eigen::Matrix3d::Identity() + a * k + b * k * k;
}

Eigen::Quaterniond expmap_to_quaternion(const Eigen::Vector3d& r) {
  const double t2 = r.squaredNorm(), t = std::sqrt(t2);
  const double s = t < 1e-4 ? 0.5 - t2 / 48 : std::sin(t / 2) / t;
  return Eigen::Quaterniond(std::cos(t / 2), s * r.x(), s * r.y(), s * r.z());
}

Eigen::Vector3d quaternion_to_expmap(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // the same rotation, angle <= π
  const Eigen::Vector3d v = q.vec();
  const double n = v.norm();
  if (n < 1e-12) return v * (2 / q.w());
  return v * (2 * std::atan2(n, q.w()) / n);
}

Eigen::Vector3d matrix_to_expmap(const Eigen::Matrix3d& m) { return quaternion_to_expmap(Eigen::Quaterniond(m)); }

Eigen::Vector3d closest_expmap(const Eigen::Vector3d& r, const Eigen::Vector3d& previous) {
  const double t = r.norm();
  if (t < 1e-9) return r;
  const Eigen::Vector3d axis = r / t;
  // |axis·(t + 2πk) − p|² is smallest when t + 2πk is nearest to p's component along axis.
  const double k = std::round((axis.dot(previous) - t) / (2 * std::numbers::pi));
  return axis * (t + 2 * std::numbers::pi * k);
}

void fix_expmap_continuity(double* data, int frames, int stride) {
  for (int f = 1; f < frames; ++f) {
    Eigen::Map<Eigen::Vector3d> cur(data + static_cast<size_t>(f) * stride);
    const Eigen::Map<const Eigen::Vector3d> prev(data + static_cast<size_t>(f - 1) * stride);
    cur = closest_expmap(cur, prev);
  }
}

double rotation_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return matrix_to_expmap(a.transpose() * b).norm();
}

}  // namespace transgesture
