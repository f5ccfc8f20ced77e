#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {
fs::path temp_dir() {
  fs::path d = transgesture::test::scratch_root("tg_npy");
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(Npy, Float32RoundTrip) {
  const fs::path p = temp_dir() / "a.npy";
  std::vector<float> v = {1.5f, -2.f, 3.25f, 0.f, 1e-7f, 7.f};
  write_npy(p, v.data(), 2, 3);
  const NpyArray a = read_npy(p);
  ASSERT_EQ(a.shape, (std::vector<size_t>{2, 3}));
  for (size_t i = 0; i < v.size(); ++i) EXPECT_EQ(a.data[i], v[i]);
  EXPECT_EQ(a.at(1, 2), 7.0);
}

TEST(Npy, HeaderIsAlignedTo64Bytes) {
  const fs::path p = temp_dir() / "b.npy";
  double d[3] = {1, 2, 3};
  write_npy(p, d, 3, 0);
  const std::string bytes = read_file(p);
  EXPECT_EQ((bytes.size() - 3 * sizeof(double)) % 64, 0u);
  EXPECT_NE(bytes.find("'shape': (3,)"), std::string::npos);
  EXPECT_EQ(read_npy(p).shape, (std::vector<size_t>{3}));
}

TEST(Npy, RejectsTruncatedAndForeignFiles) {
  const fs::path p = temp_dir() / "c.npy";
  float f[4] = {1, 2, 3, 4};
  write_npy(p, f, 2, 2);
  std::string bytes = read_file(p);
  write_file_atomic(p, bytes.substr(0, bytes.size() - 3));
  EXPECT_THROW(read_npy(p), Error);
  write_file_atomic(p, std::string("hello world, not numpy"));
  EXPECT_THROW(read_npy(p), Error);
  EXPECT_THROW(read_npy(temp_dir() / "missing.npy"), Error);
}

TEST(FileIo, FailedWriteLeavesTargetUntouched) {
  const fs::path p = temp_dir() / "keep.txt";
  write_file_atomic(p, std::string("old"));
  EXPECT_THROW(write_file_atomic(p, [](std::ostream&) { throw Error("boom"); }), Error);
  EXPECT_EQ(read_file(p), "old");
  for (const auto& e : fs::directory_iterator(p.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".keep.txt.tmp"), std::string::npos);
}

TEST(FileIo, MissingDirectoryIsAnError) {
  try {
    write_file_atomic(temp_dir() / "no" / "such" / "dir.txt", std::string("x"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dir.txt"), std::string::npos);
  }
}
