// Test programs' scratch folders: TMP/<prefix>_<pid>, so parallel test processes (ctest -j)
// and reruns never see each other's files. Each is removed when the program ends with every
// test passed; a failed test's files stay for a look.
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <set>
#include <string>

namespace transgesture::test {

namespace detail {
struct ScratchRoots {
  std::mutex mu;
  std::set<std::filesystem::path> roots;
  ~ScratchRoots() {
    const ::testing::UnitTest* u = ::testing::UnitTest::GetInstance();
    if (!u || !u->Passed()) return;
    std::error_code ec;
    for (const auto& r : roots) std::filesystem::remove_all(r, ec);
  }
};
inline ScratchRoots& scratch_roots() {
  static ScratchRoots s;
  return s;
}
}  // namespace detail

// TMP/<prefix>_<pid> (not created here), removed at exit if every test passed.
inline std::filesystem::path scratch_root(const std::string& prefix) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(::getpid()));
  detail::ScratchRoots& s = detail::scratch_roots();
  std::lock_guard<std::mutex> lock(s.mu);
  s.roots.insert(p);
  return p;
}

// A fresh, empty folder TMP/<prefix>_<pid>/<name> (emptied first).
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d = scratch_root(prefix) / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace transgesture::test
