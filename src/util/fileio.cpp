#include "util/fileio.hpp"

#include <fstream>
#include <random>
#include <sstream>
#include <system_error>
#include <unistd.h>

#include "transgesture/error.hpp"

namespace transgesture {
namespace fs = std::filesystem;

namespace {
fs::path temp_sibling(const fs::path& path) {
  static thread_local std::mt19937_64 rng(std::random_device{}() ^ static_cast<uint64_t>(getpid()));
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp" << std::hex << rng();
  return path.parent_path() / name.str();
}
}  // namespace

void write_file_atomic(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path tmp = temp_sibling(path);
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(path.string(), "cannot open for writing");
    write(out);
    out.flush();
    if (!out) fail(path.string(), "write failed (disk full?)");
    out.close();
    if (out.fail()) fail(path.string(), "close failed");
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) fail(path.string(), "cannot rename temporary file into place: " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void write_file_atomic(const fs::path& path, const std::string& bytes) {
  write_file_atomic(path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path.string(), "no such file");
  if (fs::is_directory(path, ec)) fail(path.string(), "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail(path.string(), "read error");
  return ss.str();
}

}  // namespace transgesture
