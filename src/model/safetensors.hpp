// safetensors: the file format of model weights and training checkpoints.
//
// Layout (https://github.com/huggingface/safetensors): an 8-byte little-endian u64 N, then N
// bytes of UTF-8 JSON starting with '{' (right-padded with spaces), then the byte buffer.
// The JSON maps each tensor name to {"dtype", "shape", "data_offsets": [begin, end]} (offsets
// relative to the buffer start); the optional "__metadata__" maps strings to strings.
// Tensor data is little-endian, row-major (C order).
//
// Reading is strict: any malformed file is an Error naming the file and the fault (header
// length, JSON, dtype, shape, offsets, holes or overlaps in the buffer, duplicate keys, ...).
// Nothing is allocated beyond the file size before the header has been validated.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace transgesture {

// The element types we read and write (a subset of the spec's; others are rejected by name).
enum class DType { F32, F64, F16, BF16, I8, U8, I32, I64 };

size_t dtype_size(DType d);                           // bytes per element
const char* dtype_name(DType d);                      // "F32", "BF16", ...
std::optional<DType> dtype_from_name(std::string_view name);  // nullopt if not one of ours
bool dtype_is_float(DType d);

// IEEE binary16 and bfloat16 conversions. Narrowing rounds to nearest, ties to even;
// overflow gives ±Inf, NaN stays NaN (quiet, sign and top payload bits kept), subnormals are
// handled exactly. Widening is exact. The double versions round once (no double rounding).
uint16_t float_to_half(float f);
uint16_t double_to_half(double d);
float half_to_float(uint16_t h);
uint16_t float_to_bfloat16(float f);
uint16_t double_to_bfloat16(double d);
float bfloat16_to_float(uint16_t b);

struct Tensor {
  DType dtype = DType::F32;
  std::vector<int64_t> shape;  // empty = scalar (one element)
  std::vector<uint8_t> bytes;  // numel() * dtype_size(dtype) bytes, little-endian

  // Number of elements (product of shape; 1 for a scalar). Throws Error on overflow.
  size_t numel() const;

  // Builders. `values.size()` must equal the shape's element count (Error otherwise).
  // Floats may be stored as F32, F64, F16 or BF16; integers as any integer dtype, each value
  // checked to fit (Error naming the first that does not).
  static Tensor from_bytes(DType dtype, std::vector<int64_t> shape, std::vector<uint8_t> bytes);
  static Tensor from_floats(std::vector<int64_t> shape, std::span<const float> values,
                            DType dtype = DType::F32);
  static Tensor from_doubles(std::vector<int64_t> shape, std::span<const double> values,
                             DType dtype = DType::F64);
  static Tensor from_ints(std::vector<int64_t> shape, std::span<const int64_t> values,
                          DType dtype = DType::I64);

  // Readers. to_floats/to_doubles accept every dtype (F64 -> float rounds to nearest;
  // integers convert as by static_cast). to_ints accepts integer dtypes only and otherwise
  // throws Error("<where>: ..."), so callers can name the tensor.
  std::vector<float> to_floats() const;
  std::vector<double> to_doubles() const;
  std::vector<int64_t> to_ints(std::string_view where = "tensor") const;

  bool operator==(const Tensor&) const = default;
};

// Formats a shape as "[2, 3]" for messages.
std::string shape_string(const std::vector<int64_t>& shape);

class SafeTensors {
 public:
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;
  std::string source = "safetensors";  // file name used in error messages

  bool has(const std::string& name) const { return tensors.count(name) != 0; }
  // Throws Error naming the source, the missing tensor and the tensors present.
  const Tensor& get(const std::string& name) const;
  // get() plus a shape check; throws Error with the expected and the found shape.
  const Tensor& require_shape(const std::string& name, const std::vector<int64_t>& shape) const;
  // Throws Error naming the source and the missing key.
  const std::string& metadata_at(const std::string& key) const;

  bool operator==(const SafeTensors& o) const {
    return tensors == o.tensors && metadata == o.metadata;
  }
};

// Parses a whole file image; `source` names it in error messages.
SafeTensors parse_safetensors(std::string_view bytes, const std::string& source);
SafeTensors read_safetensors(const std::filesystem::path& path);

// Serialises: header JSON with "__metadata__" first (omitted when empty), then tensors in name
// order, their data packed in the same order with no gaps; the header is space-padded so the
// buffer starts at a multiple of 8. Throws Error for a tensor whose byte size does not match
// its shape, the reserved name "__metadata__", or strings that are not valid UTF-8.
std::string format_safetensors(const SafeTensors& st);
// Writes format_safetensors(st) atomically (write_file_atomic).
void write_safetensors(const std::filesystem::path& path, const SafeTensors& st);

}  // namespace transgesture
