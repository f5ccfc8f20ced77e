// tg_npy_diff A.npy B.npy LIMIT: the largest absolute difference between two arrays of the
// same shape (where, and both values), then exit 0 if it is <= LIMIT, 1 if above (or any
// NaN), 2 on a usage error or arrays that cannot be compared. scripts/test-arm64 compares
// `generate --raw-out` of the arm64 build with the x86 one. Build tree only.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "util/npy.hpp"

int main(int argc, char** argv) {
  char* end = nullptr;
  const double limit = argc == 4 ? std::strtod(argv[3], &end) : -1;
  if (argc != 4 || *end != '\0' || !(limit >= 0)) {
    std::fprintf(stderr, "usage: %s A.npy B.npy LIMIT (LIMIT >= 0)\n", argv[0]);
    return 2;
  }
  try {
    const transgesture::NpyArray a = transgesture::read_npy(argv[1]), b = transgesture::read_npy(argv[2]);
    if (a.shape != b.shape || a.data.empty()) {
      std::fprintf(stderr, "tg_npy_diff: %s and %s differ in shape or are empty\n", argv[1], argv[2]);
      return 2;
    }
    double worst = 0;
    size_t at = 0;
    for (size_t i = 0; i < a.data.size(); ++i) {
      const double d = std::abs(a.data[i] - b.data[i]);
      if (!(d <= worst)) worst = d, at = i;  // a NaN is the worst difference and stays
      if (std::isnan(worst)) break;
    }
    std::printf("largest difference %.3g (limit %.3g) over %zu rows x %zu: row %zu, column %zu: %.9g vs %.9g\n",
                worst, limit, a.rows(), a.cols(), at / a.cols(), at % a.cols(), a.data[at], b.data[at]);
    return worst <= limit ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tg_npy_diff: %s\n", e.what());
    return 2;
  }
}
