// Rotations in double precision: Euler angles in any of the six Tait-Bryan orders,
// rotation matrices, exponential maps (rotation vectors) and quaternions.
//
// Convention (the BVH one): angles are listed in channel order and compose intrinsically,
// i.e. channels "Zrotation Xrotation Yrotation" with angles (z, x, y) give R = Rz(z)·Rx(x)·Ry(y).
#pragma once
#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace transgesture {

// The axes (0 = X, 1 = Y, 2 = Z) of three Euler angles in channel order, e.g. ZXY = {2, 0, 1}.
// All three must differ.
using EulerOrder = std::array<int, 3>;

// Parses "ZXY" (case-insensitive) into an EulerOrder; throws Error otherwise.
EulerOrder euler_order(const char* name);

Eigen::Matrix3d axis_rotation(int axis, double radians);

// Degrees in channel order -> matrix.
Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& degrees, const EulerOrder& order);

// Matrix -> degrees in channel order; first and last angle in (-180, 180], middle in [-90, 90].
// At gimbal lock (middle angle = ±90) the first angle is set to 0.
Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& r, const EulerOrder& order);

// Rotation vector (axis · angle in radians) <-> matrix. matrix_to_expmap returns |r| <= π.
Eigen::Matrix3d expmap_to_matrix(const Eigen::Vector3d& r);
Eigen::Vector3d matrix_to_expmap(const Eigen::Matrix3d& m);
Eigen::Quaterniond expmap_to_quaternion(const Eigen::Vector3d& r);
Eigen::Vector3d quaternion_to_expmap(const Eigen::Quaterniond& q);

// Returns the rotation vector r + 2πk·r̂ (the same rotation for every integer k; k = -1 is
// −r̂·(2π−|r|)) that is closest to `previous`. Vectors shorter than 1e-9 have no axis and
// are returned unchanged.
Eigen::Vector3d closest_expmap(const Eigen::Vector3d& r, const Eigen::Vector3d& previous);

// Makes a sequence of rotation vectors continuous in place: frame f is replaced by its
// equivalent closest to frame f-1. `data` holds `frames` vectors spaced `stride` doubles apart.
void fix_expmap_continuity(double* data, int frames, int stride);

// Angle in radians of the rotation taking a to b (0..π), for comparing rotations.
double rotation_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace transgesture
