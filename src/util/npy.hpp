// NumPy .npy files (format 1.0/2.0/3.0, little-endian float32/float64, C order), so that
// Python users can np.load our features and tests can read golden files from PyTorch/scipy.
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace transgesture {

struct NpyArray {
  std::vector<size_t> shape;
  std::vector<double> data;  // values in C order, whatever the stored dtype
  size_t rows() const { return shape.empty() ? 1 : shape[0]; }
  size_t cols() const;       // product of all but the first dimension
  double at(size_t r, size_t c) const { return data[r * cols() + c]; }
};

// Reads a .npy file of dtype <f4, <f8, <i4 or <i8; throws Error naming the file otherwise.
NpyArray read_npy(const std::filesystem::path& path);

// Writes a row-major [rows, cols] array atomically (cols == 0 writes a 1-D array of rows).
void write_npy(const std::filesystem::path& path, const float* data, size_t rows, size_t cols);
void write_npy(const std::filesystem::path& path, const double* data, size_t rows, size_t cols);

}  // namespace transgesture
