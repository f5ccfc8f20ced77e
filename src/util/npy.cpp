#include "util/npy.hpp"

#include <cstdint>
#include <cstring>
#include <sstream>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

size_t NpyArray::cols() const {
  size_t c = 1;
  for (size_t i = 1; i < shape.size(); ++i) c *= shape[i];
  return c;
}

namespace {

std::string header_dict(const char* descr, size_t rows, size_t cols) {
  std::ostringstream h;
  h << "{'descr': '" << descr << "', 'fortran_order': False, 'shape': (" << rows;
  if (cols == 0) h << ",";
  else h << ", " << cols;
  h << "), }";
  std::string s = h.str();
  // Pad with spaces so that magic + len + header is a multiple of 64, ending in '\n'.
  const size_t total = 10 + s.size() + 1;
  s.append((64 - total % 64) % 64, ' ');
  s.push_back('\n');
  return s;
}

template <typename T>
void write_impl(const std::filesystem::path& path, const char* descr, const T* data, size_t rows, size_t cols) {
  const std::string header = header_dict(descr, rows, cols);
  const size_t n = rows * (cols == 0 ? 1 : cols);
  write_file_atomic(path, [&](std::ostream& out) {
    out.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = static_cast<uint16_t>(header.size());
    const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
    out.write(len_bytes, 2);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
  });
}

std::string dict_value(const std::string& header, const std::string& key, const std::string& file) {
  const size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) fail(file, "npy header has no '" + key + "'");
  size_t v = header.find(':', k);
  if (v == std::string::npos) fail(file, "npy header is malformed");
  ++v;
  while (v < header.size() && header[v] == ' ') ++v;
  size_t end = v;
  if (header[v] == '(') end = header.find(')', v) + 1;
  else if (header[v] == '\'') end = header.find('\'', v + 1) + 1;
  else end = header.find_first_of(",}", v);
  if (end == std::string::npos || end <= v) fail(file, "npy header is malformed");
  return header.substr(v, end - v);
}

std::vector<size_t> parse_shape(const std::string& s, const std::string& file) {
  std::vector<size_t> shape;
  std::string inner = s.substr(1, s.size() - 2);
  std::stringstream ss(inner);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t a = item.find_first_not_of(' ');
    if (a == std::string::npos) continue;
    try {
      shape.push_back(std::stoull(item.substr(a)));
    } catch (...) {
      fail(file, "npy shape is not a list of integers: " + s);
    }
  }
  return shape;
}

template <typename T>
void convert(const char* p, size_t n, std::vector<double>& out) {
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, p + i * sizeof(T), sizeof(T));
    out[i] = static_cast<double>(v);
  }
}

}  // namespace

void write_npy(const std::filesystem::path& path, const float* data, size_t rows, size_t cols) {
  write_impl(path, "<f4", data, rows, cols);
}
void write_npy(const std::filesystem::path& path, const double* data, size_t rows, size_t cols) {
  write_impl(path, "<f8", data, rows, cols);
}

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string bytes = read_file(path);
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0) fail(file, "not a .npy file");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) fail(file, "truncated .npy header");
    uint32_t l;
    std::memcpy(&l, bytes.data() + 8, 4);
    header_len = l;
    offset = 12;
  } else {
    fail(file, "unsupported .npy version " + std::to_string(major));
  }
  if (offset + header_len > bytes.size()) fail(file, "truncated .npy header");
  const std::string header = bytes.substr(offset, header_len);
  const std::string descr = dict_value(header, "descr", file);
  if (dict_value(header, "fortran_order", file) != "False") fail(file, "Fortran-order .npy is not supported");
  NpyArray arr;
  arr.shape = parse_shape(dict_value(header, "shape", file), file);
  size_t n = 1;
  for (size_t d : arr.shape) n *= d;
  const char* p = bytes.data() + offset + header_len;
  const size_t avail = bytes.size() - offset - header_len;
  size_t item = 0;
  if (descr == "'<f4'" || descr == "'<i4'") item = 4;
  else if (descr == "'<f8'" || descr == "'<i8'") item = 8;
  else fail(file, "unsupported .npy dtype " + descr);
  if (avail < n * item) fail(file, "truncated .npy data: expected " + std::to_string(n * item) + " bytes, found " + std::to_string(avail));
  if (descr == "'<f4'") convert<float>(p, n, arr.data);
  else if (descr == "'<f8'") convert<double>(p, n, arr.data);
  else if (descr == "'<i4'") convert<int32_t>(p, n, arr.data);
  else convert<int64_t>(p, n, arr.data);
  return arr;
}

}  // namespace transgesture
