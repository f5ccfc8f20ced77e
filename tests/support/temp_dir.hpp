// A fresh, empty folder for a test's files: TMP/<prefix>_<pid>/<name>, emptied first, so
// parallel test processes (ctest -j) and reruns never see each other's files.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>

namespace transgesture::test {

inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  namespace fs = std::filesystem;
  fs::path d = fs::temp_directory_path() / (prefix + "_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace transgesture::test
