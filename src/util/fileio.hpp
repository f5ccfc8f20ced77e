// Whole-file I/O. Files the tool writes appear whole or not at all: data goes to a
// temporary file beside the target, which is renamed over it only after a successful close.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace transgesture {

// Calls write(stream) on a temporary sibling of `path`, then renames it to `path`.
// Throws Error naming `path` if writing fails; the target is then left untouched.
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write);

// Convenience: writes `bytes` atomically.
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);

// Reads a whole file; throws Error naming the file if it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

}  // namespace transgesture
