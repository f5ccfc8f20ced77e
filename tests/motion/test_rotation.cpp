#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "motion/rotation.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;
const char* kOrders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

// Independent reference: a rotation about a coordinate axis written out by hand.
Matrix3d ref_axis(int axis, double deg) {
  const double c = std::cos(deg * kPi / 180), s = std::sin(deg * kPi / 180);
  Matrix3d m;
  if (axis == 0) m << 1, 0, 0, 0, c, -s, 0, s, c;
  if (axis == 1) m << c, 0, s, 0, 1, 0, -s, 0, c;
  if (axis == 2) m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

std::vector<Vector3d> test_angles() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-180, 180), mid(-90, 90);
  std::vector<Vector3d> v = {{0, 0, 0}, {10, 20, 30}, {179.9, -89.99, 45}, {0, 90, 0}, {30, -90, 60},
                             {180, 0, 0}, {0, 0, -180}, {45, 89.9999999, -45}};
  for (int i = 0; i < 200; ++i) v.push_back({u(rng), mid(rng), u(rng)});
  return v;
}
}  // namespace

TEST(Rotation, AxisRotationsHaveTheRightHand) {
  EXPECT_TRUE((axis_rotation(2, kPi / 2) * Vector3d::UnitX()).isApprox(Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((axis_rotation(0, kPi / 2) * Vector3d::UnitY()).isApprox(Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((axis_rotation(1, kPi / 2) * Vector3d::UnitZ()).isApprox(Vector3d::UnitX(), 1e-12));
}

TEST(Rotation, BvhOrderIsIntrinsic) {
  // Channels "Zrotation Xrotation Yrotation" = (90, 90, 0): R = Rz(90)·Rx(90).
  // Rx(90) takes +Y to +Z, Rz(90) leaves +Z alone: the result is +Z. (Extrinsic Rx·Rz gives -X.)
  const Matrix3d r = euler_to_matrix(Vector3d(90, 90, 0), euler_order("ZXY"));
  EXPECT_TRUE((r * Vector3d::UnitY()).isApprox(Vector3d::UnitZ(), 1e-12));
  for (const char* name : kOrders) {
    const EulerOrder o = euler_order(name);
    const Vector3d a(12, -34, 56);
    const Matrix3d want = ref_axis(o[0], a[0]) * ref_axis(o[1], a[1]) * ref_axis(o[2], a[2]);
    EXPECT_LT((euler_to_matrix(a, o) - want).norm(), 1e-12) << name;
  }
}

TEST(Rotation, EulerMatrixEulerRoundTripsForAllOrders) {
  for (const char* name : kOrders) {
    const EulerOrder o = euler_order(name);
    for (const Vector3d& a : test_angles()) {
      const Matrix3d r = euler_to_matrix(a, o);
      const Vector3d b = matrix_to_euler(r, o);
      EXPECT_LT(rotation_distance(r, euler_to_matrix(b, o)), 1e-9) << name << " " << a.transpose();
      EXPECT_LE(std::fabs(b[1]), 90.0 + 1e-9);
      // Away from gimbal lock the angles themselves come back (up to 360° wraps).
      if (std::fabs(a[1]) < 89 && std::fabs(a[0]) < 179.9 && std::fabs(a[2]) < 179.9) {
        EXPECT_LT((a - b).norm(), 1e-8) << name << " " << a.transpose();
      }
    }
  }
}

TEST(Rotation, EulerExpmapEulerRoundTripsForAllOrders) {
  for (const char* name : kOrders) {
    const EulerOrder o = euler_order(name);
    for (const Vector3d& a : test_angles()) {
      const Vector3d r = matrix_to_expmap(euler_to_matrix(a, o));
      EXPECT_LE(r.norm(), kPi + 1e-12);
      const Vector3d b = matrix_to_euler(expmap_to_matrix(r), o);
      EXPECT_LT(rotation_distance(euler_to_matrix(a, o), euler_to_matrix(b, o)), 1e-9) << name;
    }
  }
}

TEST(Rotation, ExpmapHandComputed) {
  EXPECT_LT((expmap_to_matrix(Vector3d(0, 0, kPi / 2)) - ref_axis(2, 90)).norm(), 1e-12);
  EXPECT_LT((expmap_to_matrix(Vector3d(-kPi / 3, 0, 0)) - ref_axis(0, -60)).norm(), 1e-12);
  EXPECT_TRUE(matrix_to_expmap(ref_axis(1, 30)).isApprox(Vector3d(0, kPi / 6, 0), 1e-12));
  EXPECT_EQ(matrix_to_expmap(Matrix3d::Identity()), Vector3d::Zero());
}

TEST(Rotation, ExpmapRobustNearZeroAndPi) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int i = 0; i < 100; ++i) {
    const Vector3d axis = Vector3d(g(rng), g(rng), g(rng)).normalized();
    for (double angle : {1e-12, 1e-8, 1e-5, 1e-3, 0.5, 2.0, kPi - 1e-3, kPi - 1e-7, kPi - 1e-10}) {
      const Vector3d r = axis * angle;
      const Matrix3d want = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      const Matrix3d m = expmap_to_matrix(r);
      EXPECT_LT((m - want).norm(), 1e-14 + 1e-15 * angle);
      const Vector3d back = matrix_to_expmap(m);
      // Relative accuracy for tiny angles, absolute near π.
      EXPECT_LT((back - r).norm(), angle < 1e-3 ? 1e-9 * angle : 1e-8) << angle;
      EXPECT_NEAR(expmap_to_quaternion(r).norm(), 1.0, 1e-15);
    }
    // Exactly π: either sign of the axis is the same rotation.
    const Vector3d back = matrix_to_expmap(Eigen::AngleAxisd(kPi, axis).toRotationMatrix());
    EXPECT_NEAR(back.norm(), kPi, 1e-9);
    EXPECT_NEAR(std::fabs(back.normalized().dot(axis)), 1.0, 1e-9);
  }
}

TEST(Rotation, ContinuityAcrossPiAndFullTurns) {
  const Vector3d axis = Vector3d(1, -2, 0.5).normalized();
  std::vector<double> seq;
  const int n = 120;
  for (int f = 0; f < n; ++f) {  // angle sweeps 2.5 -> 9.5 rad: crosses π, 2π and 3π
    const double angle = 2.5 + 7.0 * f / (n - 1);
    const Vector3d r = matrix_to_expmap(Eigen::AngleAxisd(angle, axis).toRotationMatrix());
    seq.insert(seq.end(), {r.x(), r.y(), r.z()});
  }
  fix_expmap_continuity(seq.data(), n, 3);
  for (int f = 0; f < n; ++f) {
    const double angle = 2.5 + 7.0 * f / (n - 1);
    EXPECT_LT((Eigen::Map<Vector3d>(seq.data() + 3 * f) - axis * angle).norm(), 1e-9) << f;
  }
}

TEST(Rotation, ClosestExpmapPicksTheNearEquivalent) {
  const Vector3d r(0, 0, kPi - 0.1);
  // Previous frame was just past π the other way: -r̂(2π - |r|) is closer.
  const Vector3d c = closest_expmap(r, Vector3d(0, 0, -(kPi - 0.05)));
  EXPECT_TRUE(c.isApprox(Vector3d(0, 0, -(kPi + 0.1)), 1e-12));
  EXPECT_EQ(closest_expmap(r, r), r);
  EXPECT_EQ(closest_expmap(Vector3d::Zero(), Vector3d(3, 0, 0)), Vector3d::Zero());
  // Same rotation whichever representative is picked.
  EXPECT_LT(rotation_distance(expmap_to_matrix(r), expmap_to_matrix(c)), 1e-12);
}

TEST(Rotation, EulerOrderParsing) {
  EXPECT_EQ(euler_order("zxy"), (EulerOrder{2, 0, 1}));
  EXPECT_THROW(euler_order("ZZY"), Error);
  EXPECT_THROW(euler_order("XY"), Error);
  EXPECT_THROW(euler_order("ABC"), Error);
}
