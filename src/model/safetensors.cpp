#include "model/safetensors.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {

static_assert(std::endian::native == std::endian::little,
              "safetensors data is little-endian; this reader copies bytes as they are");

using nlohmann::json;

// ---------------------------------------------------------------------------------------
// dtypes

namespace {
struct DTypeInfo {
  DType dtype;
  const char* name;
  size_t size;
  bool is_float;
};
constexpr DTypeInfo kDTypes[] = {
    {DType::F32, "F32", 4, true},  {DType::F64, "F64", 8, true}, {DType::F16, "F16", 2, true},
    {DType::BF16, "BF16", 2, true}, {DType::I8, "I8", 1, false},  {DType::U8, "U8", 1, false},
    {DType::I32, "I32", 4, false}, {DType::I64, "I64", 8, false},
};
// Names the spec defines that we do not support, so the message can say "unsupported".
constexpr const char* kOtherSpecDTypes[] = {"BOOL", "I16", "U16", "U32", "U64", "F8_E5M2", "F8_E4M3"};

const DTypeInfo& info(DType d) {
  for (const auto& i : kDTypes)
    if (i.dtype == d) return i;
  fail("safetensors", "invalid DType value " + std::to_string(static_cast<int>(d)));
}
}  // namespace

size_t dtype_size(DType d) { return info(d).size; }
const char* dtype_name(DType d) { return info(d).name; }
bool dtype_is_float(DType d) { return info(d).is_float; }

std::optional<DType> dtype_from_name(std::string_view name) {
  for (const auto& i : kDTypes)
    if (name == i.name) return i.dtype;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// 16-bit floats: one generic narrowing routine over the IEEE field layout, so float and
// double sources both round exactly once.

namespace {
uint16_t narrow_bits(uint64_t bits, int src_exp, int src_man, int dst_exp, int dst_man) {
  const uint64_t sign = (bits >> (src_exp + src_man)) & 1;
  const int64_t e = static_cast<int64_t>((bits >> src_man) & ((uint64_t{1} << src_exp) - 1));
  const uint64_t m = bits & ((uint64_t{1} << src_man) - 1);
  const int64_t src_emax = (int64_t{1} << src_exp) - 1, src_bias = (int64_t{1} << (src_exp - 1)) - 1;
  const uint64_t dst_emax = (uint64_t{1} << dst_exp) - 1;
  const int64_t dst_bias = (int64_t{1} << (dst_exp - 1)) - 1;
  const uint64_t sign_bit = sign << (dst_exp + dst_man);
  const uint64_t inf = dst_emax << dst_man;
  if (e == src_emax) {
    if (m == 0) return static_cast<uint16_t>(sign_bit | inf);
    const uint64_t quiet = uint64_t{1} << (dst_man - 1);  // keeps NaN a NaN after truncation
    return static_cast<uint16_t>(sign_bit | inf | quiet | (m >> (src_man - dst_man)));
  }
  const uint64_t sig = e == 0 ? m : (m | (uint64_t{1} << src_man));
  if (sig == 0) return static_cast<uint16_t>(sign_bit);
  const int64_t exp2 = (e == 0 ? 1 : e) - src_bias - src_man;  // value = sig * 2^exp2
  const int64_t msb = 63 - std::countl_zero(sig);
  const int64_t dst_e = msb + exp2 + dst_bias;  // biased target exponent if normal
  const int64_t quantum = dst_e >= 1 ? msb + exp2 - dst_man : 1 - dst_bias - dst_man;
  const int64_t shift = quantum - exp2;
  uint64_t t = 0;
  if (shift <= 0) {
    t = sig << -shift;
  } else if (shift < 64) {
    t = sig >> shift;
    const uint64_t rem = sig & ((uint64_t{1} << shift) - 1), half = uint64_t{1} << (shift - 1);
    if (rem > half || (rem == half && (t & 1))) ++t;
  }  // else: below a quarter of the smallest subnormal, rounds to zero
  // The hidden bit of t carries into the exponent field, as does a rounding overflow.
  const uint64_t out = (dst_e >= 1 ? static_cast<uint64_t>(dst_e - 1) << dst_man : 0) + t;
  return static_cast<uint16_t>(sign_bit | std::min(out, inf));
}
}  // namespace

uint16_t float_to_half(float f) { return narrow_bits(std::bit_cast<uint32_t>(f), 8, 23, 5, 10); }
uint16_t double_to_half(double d) { return narrow_bits(std::bit_cast<uint64_t>(d), 11, 52, 5, 10); }
uint16_t float_to_bfloat16(float f) { return narrow_bits(std::bit_cast<uint32_t>(f), 8, 23, 8, 7); }
uint16_t double_to_bfloat16(double d) {
  return narrow_bits(std::bit_cast<uint64_t>(d), 11, 52, 8, 7);
}
float bfloat16_to_float(uint16_t b) { return std::bit_cast<float>(static_cast<uint32_t>(b) << 16); }

float half_to_float(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h >> 15) << 31;
  const uint32_t e = (h >> 10) & 0x1f, m = h & 0x3ff;
  if (e == 0x1f) return std::bit_cast<float>(sign | 0x7f800000u | (m << 13));
  const float mag = e == 0 ? std::ldexp(static_cast<float>(m), -24)
                           : std::ldexp(static_cast<float>(m | 0x400), static_cast<int>(e) - 25);
  return std::bit_cast<float>(sign | std::bit_cast<uint32_t>(mag));
}

// ---------------------------------------------------------------------------------------
// Tensor

namespace {
// Product of the shape, or nullopt on a negative entry or overflow of `limit`.
std::optional<uint64_t> checked_numel(const std::vector<int64_t>& shape, uint64_t limit) {
  for (int64_t d : shape)
    if (d < 0) return std::nullopt;
  if (std::find(shape.begin(), shape.end(), 0) != shape.end()) return 0;  // even if others overflow
  uint64_t n = 1;
  for (int64_t d : shape) {
    if (__builtin_mul_overflow(n, static_cast<uint64_t>(d), &n) || n > limit) return std::nullopt;
  }
  return n;
}

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
void store(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

// Element i of any dtype as double (exact for all but I64 beyond 2^53).
double element(const Tensor& t, size_t i) {
  const uint8_t* p = t.bytes.data() + i * dtype_size(t.dtype);
  switch (t.dtype) {
    case DType::F32: return load<float>(p);
    case DType::F64: return load<double>(p);
    case DType::F16: return half_to_float(load<uint16_t>(p));
    case DType::BF16: return bfloat16_to_float(load<uint16_t>(p));
    case DType::I8: return load<int8_t>(p);
    case DType::U8: return load<uint8_t>(p);
    case DType::I32: return load<int32_t>(p);
    case DType::I64: return static_cast<double>(load<int64_t>(p));
  }
  return 0;
}

void check_count(const std::vector<int64_t>& shape, size_t count, const char* what) {
  const auto n = checked_numel(shape, std::numeric_limits<uint64_t>::max());
  if (!n) fail(what, "shape " + shape_string(shape) + " has a negative entry or overflows");
  if (*n != count)
    fail(what, "shape " + shape_string(shape) + " holds " + std::to_string(*n) +
                   " elements but " + std::to_string(count) + " values were given");
}
}  // namespace

std::string shape_string(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

size_t Tensor::numel() const {
  const auto n = checked_numel(shape, std::numeric_limits<size_t>::max());
  if (!n) fail("tensor", "shape " + shape_string(shape) + " has a negative entry or overflows");
  return static_cast<size_t>(*n);
}

Tensor Tensor::from_bytes(DType dtype, std::vector<int64_t> shape, std::vector<uint8_t> bytes) {
  Tensor t{dtype, std::move(shape), std::move(bytes)};
  const size_t want = t.numel() * dtype_size(dtype);
  if (t.bytes.size() != want)
    fail("Tensor::from_bytes", std::string(dtype_name(dtype)) + " shape " + shape_string(t.shape) +
                                   " needs " + std::to_string(want) + " bytes, got " +
                                   std::to_string(t.bytes.size()));
  return t;
}

namespace {
template <typename T>
Tensor from_reals(std::vector<int64_t> shape, std::span<const T> v, DType dtype, const char* what) {
  check_count(shape, v.size(), what);
  if (!dtype_is_float(dtype))
    fail(what, std::string("dtype ") + dtype_name(dtype) + " is not a floating-point type");
  Tensor t{dtype, std::move(shape), std::vector<uint8_t>(v.size() * dtype_size(dtype))};
  uint8_t* p = t.bytes.data();
  for (size_t i = 0; i < v.size(); ++i) {
    switch (dtype) {
      case DType::F32: store(p + 4 * i, static_cast<float>(v[i])); break;
      case DType::F64: store(p + 8 * i, static_cast<double>(v[i])); break;
      case DType::F16:
        store(p + 2 * i, std::is_same_v<T, float> ? float_to_half(v[i]) : double_to_half(v[i]));
        break;
      default:  // BF16
        store(p + 2 * i,
              std::is_same_v<T, float> ? float_to_bfloat16(v[i]) : double_to_bfloat16(v[i]));
    }
  }
  return t;
}
}  // namespace

Tensor Tensor::from_floats(std::vector<int64_t> shape, std::span<const float> v, DType dtype) {
  return from_reals(std::move(shape), v, dtype, "Tensor::from_floats");
}
Tensor Tensor::from_doubles(std::vector<int64_t> shape, std::span<const double> v, DType dtype) {
  return from_reals(std::move(shape), v, dtype, "Tensor::from_doubles");
}

Tensor Tensor::from_ints(std::vector<int64_t> shape, std::span<const int64_t> v, DType dtype) {
  const char* what = "Tensor::from_ints";
  check_count(shape, v.size(), what);
  int64_t lo = std::numeric_limits<int64_t>::min(), hi = std::numeric_limits<int64_t>::max();
  switch (dtype) {
    case DType::I8: lo = -128, hi = 127; break;
    case DType::U8: lo = 0, hi = 255; break;
    case DType::I32: lo = std::numeric_limits<int32_t>::min(), hi = std::numeric_limits<int32_t>::max(); break;
    case DType::I64: break;
    default: fail(what, std::string("dtype ") + dtype_name(dtype) + " is not an integer type");
  }
  const size_t size = dtype_size(dtype);
  Tensor t{dtype, std::move(shape), std::vector<uint8_t>(v.size() * size)};
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] < lo || v[i] > hi)
      fail(what, "value " + std::to_string(v[i]) + " at index " + std::to_string(i) +
                     " does not fit in " + dtype_name(dtype));
    std::memcpy(t.bytes.data() + i * size, &v[i], size);  // little-endian: low bytes first
  }
  return t;
}

std::vector<float> Tensor::to_floats() const {
  std::vector<float> out(numel());
  if (dtype == DType::F32 && bytes.size() == out.size() * 4) {
    if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
    return out;
  }
  if (bytes.size() != out.size() * dtype_size(dtype)) fail("tensor", "byte size does not match shape");
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<float>(element(*this, i));
  return out;
}

std::vector<double> Tensor::to_doubles() const {
  std::vector<double> out(numel());
  if (bytes.size() != out.size() * dtype_size(dtype)) fail("tensor", "byte size does not match shape");
  for (size_t i = 0; i < out.size(); ++i) out[i] = element(*this, i);
  return out;
}

std::vector<int64_t> Tensor::to_ints(std::string_view where) const {
  if (dtype_is_float(dtype))
    fail(std::string(where), std::string("dtype is ") + dtype_name(dtype) + ", not an integer type");
  std::vector<int64_t> out(numel());
  if (bytes.size() != out.size() * dtype_size(dtype))
    fail(std::string(where), "byte size does not match shape");
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < out.size(); ++i) {
    switch (dtype) {
      case DType::I8: out[i] = load<int8_t>(p + i); break;
      case DType::U8: out[i] = load<uint8_t>(p + i); break;
      case DType::I32: out[i] = load<int32_t>(p + 4 * i); break;
      default: out[i] = load<int64_t>(p + 8 * i);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// SafeTensors lookups

const Tensor& SafeTensors::get(const std::string& name) const {
  const auto it = tensors.find(name);
  if (it != tensors.end()) return it->second;
  std::string present;
  for (const auto& [n, t] : tensors) present += (present.empty() ? "" : ", ") + n;
  fail(source, "no tensor '" + name + "' (present: " + (present.empty() ? "none" : present) + ")");
}

const Tensor& SafeTensors::require_shape(const std::string& name,
                                         const std::vector<int64_t>& shape) const {
  const Tensor& t = get(name);
  if (t.shape != shape)
    fail(source, "tensor '" + name + "' has shape " + shape_string(t.shape) + ", expected " +
                     shape_string(shape));
  return t;
}

const std::string& SafeTensors::metadata_at(const std::string& key) const {
  const auto it = metadata.find(key);
  if (it == metadata.end()) fail(source, "metadata has no key '" + key + "'");
  return it->second;
}

// ---------------------------------------------------------------------------------------
// Parsing

namespace {
constexpr uint64_t kMaxHeader = 100'000'000;  // the reference implementation's limit
constexpr size_t kMaxDepth = 8;               // real headers nest 3 deep

// Parses the header JSON, rejecting duplicate keys (which nlohmann would silently merge)
// and absurd nesting.
json parse_header(std::string_view text, const std::string& src) {
  std::vector<std::set<std::string>> keys;
  size_t depth = 0;
  auto cb = [&](int, json::parse_event_t ev, json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start: keys.emplace_back(); [[fallthrough]];
      case json::parse_event_t::array_start:
        if (++depth > kMaxDepth) fail(src, "header JSON nests deeper than " + std::to_string(kMaxDepth));
        break;
      case json::parse_event_t::object_end: keys.pop_back(); [[fallthrough]];
      case json::parse_event_t::array_end: --depth; break;
      case json::parse_event_t::key: {
        const std::string& k = parsed.get_ref<const std::string&>();
        if (!keys.back().insert(k).second) fail(src, "header has duplicate key '" + k + "'");
        break;
      }
      default: break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), cb);
  } catch (const json::exception& e) {
    fail(src, std::string("header is not valid JSON: ") + e.what());
  }
}

struct Entry {
  std::string name;
  DType dtype;
  std::vector<int64_t> shape;
  uint64_t begin, end;
};

uint64_t non_negative_int(const json& v, const std::string& src, const std::string& what) {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer()) fail(src, what + " is negative (" + v.dump() + ")");
  fail(src, what + " must be a non-negative integer, got " + v.dump());
}

DType parse_dtype(const json& v, const std::string& src, const std::string& where) {
  if (!v.is_string()) fail(src, where + ": dtype must be a string, got " + v.dump());
  const std::string& name = v.get_ref<const std::string&>();
  if (const auto d = dtype_from_name(name)) return *d;
  for (const char* other : kOtherSpecDTypes)
    if (name == other) fail(src, where + ": dtype " + name + " is not supported");
  fail(src, where + ": unknown dtype '" + name + "'");
}

Entry parse_entry(const std::string& name, const json& v, uint64_t buffer, const std::string& src) {
  const std::string where = "tensor '" + name + "'";
  if (!v.is_object()) fail(src, where + " must be a JSON object, got " + v.dump());
  for (const auto& [k, _] : v.items())
    if (k != "dtype" && k != "shape" && k != "data_offsets")
      fail(src, where + " has unexpected field '" + k + "'");
  for (const char* k : {"dtype", "shape", "data_offsets"})
    if (!v.contains(k)) fail(src, where + " has no '" + std::string(k) + "'");
  Entry e{name, parse_dtype(v["dtype"], src, where), {}, 0, 0};
  const json& shape = v["shape"];
  if (!shape.is_array()) fail(src, where + ": shape must be an array, got " + shape.dump());
  for (const json& d : shape) {
    const uint64_t n = non_negative_int(d, src, where + ": shape entry");
    if (n > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
      fail(src, where + ": shape entry " + std::to_string(n) + " is too large");
    e.shape.push_back(static_cast<int64_t>(n));
  }
  const json& off = v["data_offsets"];
  if (!off.is_array() || off.size() != 2)
    fail(src, where + ": data_offsets must be [begin, end], got " + off.dump());
  e.begin = non_negative_int(off[0], src, where + ": data_offsets begin");
  e.end = non_negative_int(off[1], src, where + ": data_offsets end");
  if (e.begin > e.end)
    fail(src, where + ": data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
                  "] end before they begin");
  if (e.end > buffer)
    fail(src, where + ": data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
                  "] lie outside the " + std::to_string(buffer) + "-byte data buffer");
  // Bounding the element count by the buffer keeps the product from overflowing.
  const auto n = checked_numel(e.shape, buffer / dtype_size(e.dtype) + 1);
  const uint64_t want = n ? *n * dtype_size(e.dtype) : 0;
  if (!n || want != e.end - e.begin)
    fail(src, where + ": " + dtype_name(e.dtype) + " shape " + shape_string(e.shape) + " needs " +
                  (n ? std::to_string(want) : std::string("more")) + " bytes but data_offsets span " +
                  std::to_string(e.end - e.begin));
  return e;
}

void parse_metadata(const json& v, std::map<std::string, std::string>& out, const std::string& src) {
  if (!v.is_object()) fail(src, "__metadata__ must be a JSON object, got " + v.dump());
  for (const auto& [k, val] : v.items()) {
    if (!val.is_string()) fail(src, "__metadata__ value of '" + k + "' must be a string, got " + val.dump());
    out[k] = val.get<std::string>();
  }
}

// The spec requires the buffer to be covered exactly: no overlap, no holes, no tail.
void check_layout(std::vector<Entry>& entries, uint64_t buffer, const std::string& src) {
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.begin, a.end) < std::tie(b.begin, b.end);
  });
  uint64_t cursor = 0;
  const Entry* prev = nullptr;
  for (const Entry& e : entries) {
    if (e.begin < cursor)
      fail(src, "tensors '" + prev->name + "' and '" + e.name + "' overlap in the data buffer");
    if (e.begin > cursor)
      fail(src, "data buffer bytes [" + std::to_string(cursor) + ", " + std::to_string(e.begin) +
                    ") belong to no tensor");
    cursor = e.end;
    if (e.end > e.begin) prev = &e;
  }
  if (cursor != buffer)
    fail(src, "data buffer has " + std::to_string(buffer - cursor) +
                  " trailing bytes that belong to no tensor");
}
}  // namespace

SafeTensors parse_safetensors(std::string_view bytes, const std::string& source) {
  const std::string& src = source;
  if (bytes.size() < 8)
    fail(src, "file is " + std::to_string(bytes.size()) + " bytes, too short for the 8-byte header length");
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<uint8_t>(bytes[i]);
  if (n > kMaxHeader)
    fail(src, "header length " + std::to_string(n) + " is absurd (limit " + std::to_string(kMaxHeader) + ")");
  if (n > bytes.size() - 8)
    fail(src, "header length " + std::to_string(n) + " exceeds the " +
                  std::to_string(bytes.size() - 8) + " bytes after it (file truncated?)");
  const std::string_view text = bytes.substr(8, n);
  if (text.empty() || text[0] != '{') fail(src, "header does not start with '{'");
  // nlohmann stops at a NUL as if the input ended; valid JSON never contains a raw one.
  if (const size_t z = text.find('\0'); z != text.npos)
    fail(src, "header is not valid JSON: NUL byte at offset " + std::to_string(z));
  const json header = parse_header(text, src);
  if (!header.is_object()) fail(src, "header is not a JSON object");

  const std::string_view data = bytes.substr(8 + n);
  SafeTensors st;
  st.source = source;
  std::vector<Entry> entries;
  for (const auto& [name, v] : header.items()) {
    if (name == "__metadata__") parse_metadata(v, st.metadata, src);
    else entries.push_back(parse_entry(name, v, data.size(), src));
  }
  check_layout(entries, data.size(), src);
  for (Entry& e : entries) {
    const auto* p = reinterpret_cast<const uint8_t*>(data.data()) + e.begin;
    st.tensors.emplace(e.name, Tensor{e.dtype, std::move(e.shape), std::vector<uint8_t>(p, p + (e.end - e.begin))});
  }
  return st;
}

SafeTensors read_safetensors(const std::filesystem::path& path) {
  return parse_safetensors(read_file(path), path.string());
}

// ---------------------------------------------------------------------------------------
// Writing

namespace {
std::string quoted(const std::string& s, const std::string& what) {
  try {
    return json(s).dump();
  } catch (const json::exception&) {
    fail("safetensors", what + " is not valid UTF-8");
  }
}
}  // namespace

std::string format_safetensors(const SafeTensors& st) {
  std::string header = "{";
  if (!st.metadata.empty()) {
    header += "\"__metadata__\":{";
    bool first = true;
    for (const auto& [k, v] : st.metadata) {
      if (!first) header += ',';
      first = false;
      header += quoted(k, "metadata key '" + k + "'");
      header += ':';
      header += quoted(v, "metadata value of '" + k + "'");
    }
    header += "}";
  }
  uint64_t offset = 0;
  for (const auto& [name, t] : st.tensors) {
    const std::string where = "tensor '" + name + "'";
    if (name == "__metadata__") fail(st.source, "'__metadata__' is reserved and cannot name a tensor");
    const auto n = checked_numel(t.shape, std::numeric_limits<uint64_t>::max() / 8);
    if (!n || *n * dtype_size(t.dtype) != t.bytes.size())
      fail(st.source, where + ": " + std::to_string(t.bytes.size()) + " bytes do not match " +
                          dtype_name(t.dtype) + " shape " + shape_string(t.shape));
    if (header.size() > 1) header += ",";
    header += quoted(name, where) + ":{\"dtype\":\"" + dtype_name(t.dtype) + "\",\"shape\":" +
              json(t.shape).dump() + ",\"data_offsets\":[" + std::to_string(offset) + "," +
              std::to_string(offset + t.bytes.size()) + "]}";
    offset += t.bytes.size();
  }
  header += "}";
  header.append((8 - header.size() % 8) % 8, ' ');  // the buffer starts 8-byte aligned

  std::string out;
  out.reserve(8 + header.size() + offset);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((uint64_t{header.size()} >> (8 * i)) & 0xff));
  out += header;
  for (const auto& [name, t] : st.tensors) out.append(reinterpret_cast<const char*>(t.bytes.data()), t.bytes.size());
  return out;
}

void write_safetensors(const std::filesystem::path& path, const SafeTensors& st) {
  write_file_atomic(path, format_safetensors(st));
}

}  // namespace transgesture
