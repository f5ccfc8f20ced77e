#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>

#include "model/safetensors.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path temp_dir() {
  fs::path d = transgesture::test::scratch_root("tg_safetensors");
  fs::create_directories(d);
  return d;
}

// A file image: u64 little-endian header length, header text, data buffer.
std::string make_file(const std::string& header, const std::string& buffer = "") {
  std::string out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xff));
  return out + header + buffer;
}

// Expects parse_safetensors to throw an Error naming the source and containing `needle`.
void expect_error(const std::string& bytes, const std::string& needle) {
  try {
    parse_safetensors(bytes, "bad.safetensors");
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.safetensors: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << "message: " << msg << "\nwanted: " << needle;
  }
}

std::string message_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kOneF32 = R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
const std::string kEightBytes(8, '\x01');

SafeTensors sample() {
  SafeTensors st;
  const std::vector<float> f = {1.5f, -2.f, 0.25f, 1e-7f, 3.f, -0.f};
  const std::vector<double> d = {1.0 / 3.0, -1e300, 5e-324};
  st.tensors["w.f32"] = Tensor::from_floats({2, 3}, f);
  st.tensors["w.f64"] = Tensor::from_doubles({3}, d);
  st.tensors["w.f16"] = Tensor::from_floats({6}, f, DType::F16);
  st.tensors["w.bf16"] = Tensor::from_doubles({3, 1}, d, DType::BF16);
  st.tensors["i8"] = Tensor::from_ints({2}, std::vector<int64_t>{-128, 127}, DType::I8);
  st.tensors["u8"] = Tensor::from_ints({3}, std::vector<int64_t>{0, 1, 255}, DType::U8);
  st.tensors["i32"] = Tensor::from_ints({}, std::vector<int64_t>{-7}, DType::I32);
  st.tensors["i64"] = Tensor::from_ints({1, 2}, std::vector<int64_t>{INT64_MIN, INT64_MAX});
  st.tensors["empty"] = Tensor::from_floats({0, 4}, std::vector<float>{});
  st.metadata = {{"arch", "{\"hidden\": 256}"}, {"note", "line\nbreak \"q\" \xc3\xa9"}, {"empty", ""}};
  return st;
}

}  // namespace

// ---- fp16 / bf16 -----------------------------------------------------------------------

TEST(Half, KnownBitPatterns) {
  EXPECT_EQ(float_to_half(1.0f), 0x3C00);
  EXPECT_EQ(float_to_half(-2.0f), 0xC000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7BFF);            // largest finite half
  EXPECT_EQ(float_to_half(65519.99f), 0x7BFF);           // just below the rounding midpoint
  EXPECT_EQ(float_to_half(65520.0f), 0x7C00);            // midpoint, odd mantissa: up to inf
  EXPECT_EQ(float_to_half(1.0f / 3.0f), 0x3555);         // 0.333251953125
  EXPECT_EQ(float_to_half(0.1f), 0x2E66);
  EXPECT_EQ(float_to_half(1.0f + 0x1p-11f), 0x3C00);     // tie, even mantissa stays
  EXPECT_EQ(float_to_half(1.0f + 3 * 0x1p-11f), 0x3C02); // tie, odd mantissa rounds up
  EXPECT_EQ(float_to_half(0x1p-14f), 0x0400);            // smallest normal
  EXPECT_EQ(float_to_half(0x1p-24f), 0x0001);            // smallest subnormal
  EXPECT_EQ(float_to_half(1023 * 0x1p-24f), 0x03FF);     // largest subnormal
  EXPECT_EQ(float_to_half(0x1p-25f), 0x0000);            // tie with zero: to even
  EXPECT_EQ(float_to_half(0x1.000002p-25f), 0x0001);
  EXPECT_EQ(float_to_half(3 * 0x1p-25f), 0x0002);        // 1.5 ulp: to even
  EXPECT_EQ(float_to_half(0x1p-30f), 0x0000);
  EXPECT_EQ(float_to_half(-0x1p-30f), 0x8000);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::denorm_min()), 0x0000);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7C00);
  EXPECT_EQ(float_to_half(-std::numeric_limits<float>::infinity()), 0xFC00);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::max()), 0x7C00);
  // NaN stays NaN, even when only low payload bits are set, and keeps its sign.
  for (uint32_t bits : {0x7FC00000u, 0x7F800001u, 0xFF800001u, 0x7FFFFFFFu}) {
    const uint16_t h = float_to_half(std::bit_cast<float>(bits));
    EXPECT_EQ(h & 0x7C00, 0x7C00) << std::hex << bits;
    EXPECT_NE(h & 0x03FF, 0) << std::hex << bits;
    EXPECT_EQ(h >> 15, bits >> 31);
  }
  EXPECT_EQ(half_to_float(0x3C00), 1.0f);
  EXPECT_EQ(half_to_float(0x7BFF), 65504.0f);
  EXPECT_EQ(half_to_float(0x0001), 0x1p-24f);
  EXPECT_EQ(half_to_float(0x83FF), -1023 * 0x1p-24f);
  EXPECT_EQ(half_to_float(0x3555), 0.333251953125f);
  EXPECT_EQ(std::bit_cast<uint32_t>(half_to_float(0x8000)), 0x80000000u);
  EXPECT_EQ(half_to_float(0xFC00), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(half_to_float(0x7C01)));
}

TEST(Half, EveryPatternRoundTrips) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = half_to_float(static_cast<uint16_t>(h));
    const uint16_t back = float_to_half(f);
    if ((h & 0x7C00) == 0x7C00 && (h & 0x3FF)) {
      ASSERT_TRUE(std::isnan(f));
      ASSERT_EQ(back | 0x0200, h | 0x0200) << std::hex << h;  // payload kept, made quiet
    } else {
      ASSERT_EQ(back, h) << std::hex << h;
    }
  }
}

// Rounding checked against a brute-force search over all finite positive halves.
TEST(Half, MatchesNearestEvenByExhaustiveSearch) {
  std::vector<double> values;  // all finite non-negative halves, ascending
  for (uint32_t h = 0; h < 0x7C00; ++h) values.push_back(std::ldexp((h & 0x3FF) | (h >= 0x400 ? 0x400 : 0),
                                                                    h >= 0x400 ? int(h >> 10) - 25 : -24));
  for (size_t i = 1; i < values.size(); ++i) ASSERT_LT(values[i - 1], values[i]);
  auto nearest = [&](double x) -> uint16_t {  // x >= 0
    const double max_plus_half_ulp = 65504.0 + 16.0;
    if (x >= max_plus_half_ulp) return 0x7C00;
    const size_t hi = std::lower_bound(values.begin(), values.end(), x) - values.begin();
    if (hi == values.size()) return 0x7BFF;
    if (values[hi] == x || hi == 0) return static_cast<uint16_t>(hi);
    const double dlo = x - values[hi - 1], dhi = values[hi] - x;
    if (dlo < dhi) return static_cast<uint16_t>(hi - 1);
    if (dhi < dlo) return static_cast<uint16_t>(hi);
    return static_cast<uint16_t>((hi - 1) % 2 == 0 ? hi - 1 : hi);
  };
  // Every midpoint between neighbours (exact in float) and the floats just beside it.
  for (size_t i = 0; i + 1 <= values.size(); ++i) {
    const float mid = static_cast<float>(i + 1 < values.size() ? (values[i] + values[i + 1]) / 2 : 65520.0);
    for (float f : {mid, std::nextafter(mid, 0.0f), std::nextafter(mid, 1e9f)})
      ASSERT_EQ(float_to_half(f), nearest(f)) << f;
  }
  std::mt19937 rng(5);
  std::uniform_int_distribution<uint32_t> bits(0, 0x477FFFFFu);  // floats in [0, ~65536)
  for (int i = 0; i < 20000; ++i) {
    const float f = std::bit_cast<float>(bits(rng));
    ASSERT_EQ(float_to_half(f), nearest(f)) << f;
    ASSERT_EQ(float_to_half(-f), nearest(f) | 0x8000) << f;
    const double d = f * (1.0 + std::ldexp(double(rng() % 64) - 32.0, -40));  // off-float values
    ASSERT_EQ(double_to_half(d), nearest(d)) << d;
  }
}

TEST(Half, DoubleRoundsOnce) {
  // Just above a half tie: via float it would land on the tie and round to even (0x3C00).
  const double x = 1.0 + 0x1p-11 + 0x1p-40;
  EXPECT_EQ(float_to_half(static_cast<float>(x)), 0x3C00);
  EXPECT_EQ(double_to_half(x), 0x3C01);
  EXPECT_EQ(double_to_half(1e300), 0x7C00);
  EXPECT_EQ(double_to_half(-1e-300), 0x8000);
  EXPECT_EQ(double_to_half(65504.0), 0x7BFF);
  EXPECT_EQ(double_to_bfloat16(1.0 + 0x1p-8 + 0x1p-40), 0x3F81);
  EXPECT_EQ(float_to_bfloat16(static_cast<float>(1.0 + 0x1p-8 + 0x1p-40)), 0x3F80);
}

TEST(BFloat16, KnownBitPatterns) {
  EXPECT_EQ(float_to_bfloat16(1.0f), 0x3F80);
  EXPECT_EQ(float_to_bfloat16(-2.0f), 0xC000);
  EXPECT_EQ(float_to_bfloat16(1.0f / 3.0f), 0x3EAB);                         // 0x3EAAAAAB rounds up
  EXPECT_EQ(float_to_bfloat16(3.14159265f), 0x4049);                        // 0x40490FDB rounds down
  EXPECT_EQ(float_to_bfloat16(std::bit_cast<float>(0x3F808000u)), 0x3F80);  // tie to even
  EXPECT_EQ(float_to_bfloat16(std::bit_cast<float>(0x3F818000u)), 0x3F82);  // tie, odd: up
  EXPECT_EQ(float_to_bfloat16(std::numeric_limits<float>::max()), 0x7F80);  // rounds to inf
  EXPECT_EQ(float_to_bfloat16(std::bit_cast<float>(0x00018000u)), 0x0002);  // subnormal tie
  EXPECT_EQ(float_to_bfloat16(std::bit_cast<float>(0x80008000u)), 0x8000);
  EXPECT_EQ(float_to_bfloat16(-std::numeric_limits<float>::infinity()), 0xFF80);
  for (uint32_t bits : {0x7FC00000u, 0x7F800001u, 0xFF800001u}) {
    const uint16_t b = float_to_bfloat16(std::bit_cast<float>(bits));
    EXPECT_EQ(b & 0x7F80, 0x7F80);
    EXPECT_NE(b & 0x007F, 0) << std::hex << bits;  // NaN must not become Inf
  }
  EXPECT_EQ(bfloat16_to_float(0x3F80), 1.0f);
  EXPECT_EQ(bfloat16_to_float(0x0001), std::bit_cast<float>(0x00010000u));
  // Every non-NaN bfloat16 survives a round trip through float.
  for (uint32_t b = 0; b < 0x10000; ++b) {
    if ((b & 0x7F80) == 0x7F80 && (b & 0x7F) != 0) continue;  // NaN
    ASSERT_EQ(float_to_bfloat16(bfloat16_to_float(static_cast<uint16_t>(b))), b);
  }
}

// ---- Tensor helpers ---------------------------------------------------------------------

TEST(Tensor, BuildersAndReaders) {
  const Tensor f = Tensor::from_floats({2, 2}, std::vector<float>{1, -2, 0.5f, 3});
  EXPECT_EQ(f.bytes.size(), 16u);
  EXPECT_EQ(f.numel(), 4u);
  EXPECT_EQ(f.to_floats(), (std::vector<float>{1, -2, 0.5f, 3}));
  EXPECT_EQ(f.to_doubles(), (std::vector<double>{1, -2, 0.5, 3}));
  const Tensor h = Tensor::from_floats({3}, std::vector<float>{1.0f, 1.0f / 3.0f, 1e6f}, DType::F16);
  EXPECT_EQ(h.bytes, (std::vector<uint8_t>{0x00, 0x3C, 0x55, 0x35, 0x00, 0x7C}));
  EXPECT_EQ(h.to_floats()[1], 0.333251953125f);
  const Tensor d = Tensor::from_doubles({}, std::vector<double>{0.1});
  EXPECT_EQ(d.numel(), 1u);
  EXPECT_EQ(d.to_doubles()[0], 0.1);
  EXPECT_EQ(d.to_floats()[0], 0.1f);
  const Tensor i = Tensor::from_ints({3}, std::vector<int64_t>{-1, 0, 70000}, DType::I32);
  EXPECT_EQ(i.bytes, (std::vector<uint8_t>{0xFF, 0xFF, 0xFF, 0xFF, 0, 0, 0, 0, 0x70, 0x11, 0x01, 0}));
  EXPECT_EQ(i.to_ints(), (std::vector<int64_t>{-1, 0, 70000}));
  EXPECT_EQ(i.to_floats()[2], 70000.0f);
}

TEST(Tensor, BuilderErrors) {
  EXPECT_NE(message_of([] { Tensor::from_floats({2, 2}, std::vector<float>{1, 2, 3}); })
                .find("shape [2, 2] holds 4 elements but 3 values were given"),
            std::string::npos);
  EXPECT_NE(message_of([] { Tensor::from_ints({1}, std::vector<int64_t>{256}, DType::U8); })
                .find("value 256 at index 0 does not fit in U8"),
            std::string::npos);
  EXPECT_NE(message_of([] { Tensor::from_ints({1}, std::vector<int64_t>{1}, DType::F32); })
                .find("not an integer type"),
            std::string::npos);
  EXPECT_NE(message_of([] { Tensor::from_floats({1}, std::vector<float>{1}, DType::I8); })
                .find("not a floating-point type"),
            std::string::npos);
  EXPECT_NE(message_of([] { Tensor::from_floats({1}, std::vector<float>{1}).to_ints("model: step"); })
                .find("model: step: dtype is F32"),
            std::string::npos);
  EXPECT_NE(message_of([] { Tensor::from_bytes(DType::F64, {2}, std::vector<uint8_t>(15)); })
                .find("needs 16 bytes, got 15"),
            std::string::npos);
  EXPECT_THROW(Tensor::from_floats({-1}, std::vector<float>{}), Error);
}

// ---- round trip and golden file --------------------------------------------------------

TEST(SafeTensors, RoundTripThroughFile) {
  const SafeTensors st = sample();
  const fs::path p = temp_dir() / "rt.safetensors";
  write_safetensors(p, st);
  const SafeTensors back = read_safetensors(p);
  EXPECT_TRUE(back == st);
  EXPECT_EQ(back.source, p.string());
  EXPECT_EQ(back.metadata_at("note"), "line\nbreak \"q\" \xc3\xa9");
  EXPECT_EQ(back.get("i64").to_ints(), (std::vector<int64_t>{INT64_MIN, INT64_MAX}));
  EXPECT_EQ(back.get("w.f64").to_doubles()[2], 5e-324);
  EXPECT_EQ(back.get("w.bf16").dtype, DType::BF16);
  EXPECT_EQ(back.get("i32").shape, std::vector<int64_t>{});
}

TEST(SafeTensors, WriterLayoutFollowsTheSpec) {
  const std::string bytes = format_safetensors(sample());
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<uint8_t>(bytes[i]);
  EXPECT_EQ(n % 8, 0u);  // buffer starts 8-byte aligned
  const std::string header = bytes.substr(8, n);
  const size_t last = header.find_last_not_of(' ');  // JSON, then fewer than 8 spaces
  EXPECT_EQ(header[last], '}');
  EXPECT_LT(n - last - 1, 8u);
  EXPECT_EQ(header.rfind("{\"__metadata__\":{\"arch\":", 0), 0u) << header;
  // Data packed in name order: empty, i32, i64, i8, u8, w.bf16, ...
  EXPECT_NE(header.find("\"empty\":{\"dtype\":\"F32\",\"shape\":[0,4],\"data_offsets\":[0,0]}"), std::string::npos);
  EXPECT_NE(header.find("\"i32\":{\"dtype\":\"I32\",\"shape\":[],\"data_offsets\":[0,4]}"), std::string::npos);
  EXPECT_NE(header.find("\"i64\":{\"dtype\":\"I64\",\"shape\":[1,2],\"data_offsets\":[4,20]}"), std::string::npos);
  // Total = 8 + header + all tensor bytes.
  size_t data = 0;
  for (const auto& [k, t] : sample().tensors) data += t.bytes.size();
  EXPECT_EQ(bytes.size(), 8 + n + data);
  // Empty container still makes a valid file.
  const std::string empty = format_safetensors(SafeTensors{});
  EXPECT_EQ(empty, make_file("{}      "));
  EXPECT_TRUE(parse_safetensors(empty, "e").tensors.empty());
}

TEST(SafeTensors, ReadsPythonGolden) {
  const SafeTensors st = read_safetensors(fs::path(TG_TEST_DATA) / "safetensors/golden.safetensors");
  EXPECT_EQ(st.tensors.size(), 11u);
  EXPECT_EQ(st.metadata.size(), 3u);
  EXPECT_EQ(st.metadata_at("format"), "pt");
  EXPECT_EQ(st.metadata_at("quote\"and\\slash"), "line\nbreak\ttab");
  EXPECT_EQ(st.metadata_at("unicode"), "h\xc3\xa9llo \xe6\x97\xa5\xe6\x9c\xac");
  EXPECT_EQ(st.require_shape("matrix", {2, 3}).to_floats(),
            (std::vector<float>{0.5f, -1.25f, 3.0f, 1e-3f, 65504.0f, -0.0f}));
  EXPECT_EQ(std::signbit(st.get("matrix").to_floats()[5]), true);
  EXPECT_EQ(st.require_shape("weights.f64", {3}).to_doubles(), (std::vector<double>{1.0 / 3.0, -2.5e-300, 1e300}));
  // numpy's float16 rounding must agree with ours, bit for bit.
  const std::vector<float> f16_src = {1.0f, 1.0f / 3.0f, -65504.0f, 0x1p-24f, 0.1f, 70000.0f};
  const Tensor& half = st.require_shape("half", {3, 2});
  ASSERT_EQ(half.dtype, DType::F16);
  EXPECT_EQ(half.bytes, Tensor::from_floats({3, 2}, f16_src, DType::F16).bytes);
  EXPECT_EQ(half.to_floats()[0], 1.0f);
  EXPECT_TRUE(std::isinf(half.to_floats()[5]));
  // ... and torch's bfloat16 rounding too.
  const std::vector<float> bf16_src = {1.0f, 1.0f / 3.0f, 3.14159265f, -1e-40f};
  const Tensor& bf = st.require_shape("brain.bf16", {4});
  EXPECT_EQ(bf.bytes, Tensor::from_floats({4}, bf16_src, DType::BF16).bytes);
  EXPECT_EQ(bf.bytes, (std::vector<uint8_t>{0x80, 0x3F, 0xAB, 0x3E, 0x49, 0x40, 0x01, 0x80}));
  EXPECT_EQ(st.get("layer.i64").to_ints(), (std::vector<int64_t>{INT64_MIN, INT64_MAX, 42}));
  EXPECT_EQ(st.get("ints.i32").to_ints(), (std::vector<int64_t>{INT32_MIN, INT32_MAX}));
  EXPECT_EQ(st.get("bytes.u8").to_ints(), (std::vector<int64_t>{0, 200, 255}));
  EXPECT_EQ(st.get("bytes.i8").to_ints(), (std::vector<int64_t>{-128, 0, 127}));
  EXPECT_EQ(st.require_shape("scalar", {}).to_floats(), std::vector<float>{7.0f});
  EXPECT_EQ(st.require_shape("empty", {2, 0}).bytes.size(), 0u);
  EXPECT_EQ(st.get("caf\xc3\xa9").to_floats(), std::vector<float>{2.0f});
  // Re-writing and re-reading keeps everything.
  EXPECT_TRUE(parse_safetensors(format_safetensors(st), "again") == st);
}

TEST(SafeTensors, LookupErrorsNameWhatIsWrong) {
  SafeTensors st = sample();
  st.source = "run/model.safetensors";
  EXPECT_EQ(message_of([&] { st.get("enc.gru.weight_ih_l0"); }),
            "run/model.safetensors: no tensor 'enc.gru.weight_ih_l0' (present: empty, i32, i64, i8, u8, "
            "w.bf16, w.f16, w.f32, w.f64)");
  EXPECT_EQ(message_of([&] { st.require_shape("w.f32", {3, 2}); }),
            "run/model.safetensors: tensor 'w.f32' has shape [2, 3], expected [3, 2]");
  EXPECT_EQ(&st.require_shape("w.f32", {2, 3}), &st.tensors.at("w.f32"));
  EXPECT_EQ(message_of([&] { st.metadata_at("hidden"); }),
            "run/model.safetensors: metadata has no key 'hidden'");
  EXPECT_NE(message_of([] { SafeTensors{}.get("x"); }).find("(present: none)"), std::string::npos);
}

TEST(SafeTensors, WriterRejectsInconsistentTensors) {
  SafeTensors st;
  st.tensors["bad"] = Tensor{DType::F32, {3}, std::vector<uint8_t>(8)};
  EXPECT_NE(message_of([&] { format_safetensors(st); }).find("tensor 'bad': 8 bytes do not match F32 shape [3]"),
            std::string::npos);
  st.tensors.clear();
  st.tensors["__metadata__"] = Tensor::from_floats({1}, std::vector<float>{1});
  EXPECT_NE(message_of([&] { format_safetensors(st); }).find("reserved"), std::string::npos);
  st.tensors.clear();
  st.metadata["k"] = "\xff\xfe";
  EXPECT_NE(message_of([&] { format_safetensors(st); }).find("not valid UTF-8"), std::string::npos);
  // A failed write leaves no file behind.
  const fs::path p = temp_dir() / "never.safetensors";
  EXPECT_THROW(write_safetensors(p, st), Error);
  EXPECT_FALSE(fs::exists(p));
}

// ---- malformed input -------------------------------------------------------------------

TEST(SafeTensorsMalformed, HeaderLength) {
  expect_error("", "file is 0 bytes, too short");
  expect_error(std::string("\x08\0\0\0\0\0\0", 7), "file is 7 bytes, too short");
  expect_error(std::string("\x10\0\0\0\0\0\0\0{}      ", 16), "header length 16 exceeds the 8 bytes after it");
  expect_error(std::string("\0\xe2\xf5\x05\0\0\0\0", 8) + "{}", "header length 100000256 is absurd");
  expect_error(std::string(8, '\xff'), "is absurd");
  expect_error(make_file(""), "header does not start with '{'");
  expect_error(make_file("  {}"), "header does not start with '{'");
  EXPECT_NO_THROW(parse_safetensors(make_file("{}"), "x"));  // unpadded but valid
}

TEST(SafeTensorsMalformed, HeaderJson) {
  expect_error(make_file("{\"a\": "), "header is not valid JSON");
  expect_error(make_file("{} trailing"), "header is not valid JSON");
  expect_error(make_file(std::string("{}\0\0\0\0\0\0", 8)), "header is not valid JSON");
  expect_error(make_file("{\"\xff\": 1}"), "header is not valid JSON");  // invalid UTF-8
  expect_error(make_file("{\"a\": 1}"), "tensor 'a' must be a JSON object, got 1");
  expect_error(make_file("{\"a\":" + std::string(100, '[')), "nests deeper than 8");
  expect_error(make_file(kOneF32.substr(0, kOneF32.size() - 1) + R"(,"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", kEightBytes),
               "duplicate key 'a'");
  expect_error(make_file(R"({"a":{"dtype":"F32","dtype":"F32","shape":[2],"data_offsets":[0,8]}})", kEightBytes),
               "duplicate key 'dtype'");
  expect_error(make_file(R"({"__metadata__":{"k":"v","k":"w"}})"), "duplicate key 'k'");
}

TEST(SafeTensorsMalformed, TensorEntries) {
  const auto entry = [](const std::string& fields) { return make_file("{\"t\":{" + fields + "}}", kEightBytes); };
  expect_error(entry(R"("dtype":"F33","shape":[2],"data_offsets":[0,8])"), "tensor 't': unknown dtype 'F33'");
  expect_error(entry(R"("dtype":"BOOL","shape":[8],"data_offsets":[0,8])"), "dtype BOOL is not supported");
  expect_error(entry(R"("dtype":4,"shape":[2],"data_offsets":[0,8])"), "dtype must be a string");
  expect_error(entry(R"("shape":[2],"data_offsets":[0,8])"), "tensor 't' has no 'dtype'");
  expect_error(entry(R"("dtype":"F32","data_offsets":[0,8])"), "tensor 't' has no 'shape'");
  expect_error(entry(R"("dtype":"F32","shape":[2])"), "tensor 't' has no 'data_offsets'");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1)"), "unexpected field 'x'");
  expect_error(entry(R"("dtype":"F32","shape":2,"data_offsets":[0,8])"), "shape must be an array");
  expect_error(entry(R"("dtype":"F32","shape":[-2],"data_offsets":[0,8])"), "shape entry is negative (-2)");
  expect_error(entry(R"("dtype":"F32","shape":[2.0],"data_offsets":[0,8])"), "shape entry must be a non-negative integer");
  expect_error(entry(R"("dtype":"F32","shape":["2"],"data_offsets":[0,8])"), "shape entry must be a non-negative integer");
  expect_error(entry(R"("dtype":"F32","shape":[18446744073709551615],"data_offsets":[0,8])"), "is too large");
  expect_error(entry(R"("dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,8])"),
               "F32 shape [4294967296, 4294967296] needs more bytes but data_offsets span 8");
  expect_error(entry(R"("dtype":"F32","shape":[3],"data_offsets":[0,8])"), "F32 shape [3] needs 12 bytes but data_offsets span 8");
  expect_error(entry(R"("dtype":"F64","shape":[2],"data_offsets":[0,8])"), "needs 16 bytes");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[0])"), "data_offsets must be [begin, end]");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[0,8,9])"), "data_offsets must be [begin, end]");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[-1,8])"), "data_offsets begin is negative");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[0,"8"])"), "data_offsets end must be");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[8,0])"), "data_offsets [8, 0] end before they begin");
  expect_error(entry(R"("dtype":"F32","shape":[4],"data_offsets":[0,16])"), "data_offsets [0, 16] lie outside the 8-byte");
  expect_error(entry(R"("dtype":"F32","shape":[2],"data_offsets":[18446744073709551615,18446744073709551615])"),
               "lie outside");
}

TEST(SafeTensorsMalformed, Metadata) {
  expect_error(make_file(R"({"__metadata__":{"k":1}})"), "__metadata__ value of 'k' must be a string, got 1");
  expect_error(make_file(R"({"__metadata__":{"k":null}})"), "value of 'k' must be a string");
  expect_error(make_file(R"({"__metadata__":{"k":{"x":"y"}}})"), "value of 'k' must be a string");
  expect_error(make_file(R"({"__metadata__":["k"]})"), "__metadata__ must be a JSON object");
}

TEST(SafeTensorsMalformed, BufferLayout) {
  const std::string a = R"("a":{"dtype":"F32","shape":[2],"data_offsets":)";
  const std::string b = R"("b":{"dtype":"F32","shape":[2],"data_offsets":)";
  const std::string buf16(16, '\0');
  expect_error(make_file("{" + a + "[0,8]}," + b + "[4,12]}}", buf16), "tensors 'a' and 'b' overlap");
  expect_error(make_file("{" + a + "[0,8]}," + b + "[0,8]}}", buf16), "overlap");
  expect_error(make_file("{" + a + "[8,16]}}", buf16), "data buffer bytes [0, 8) belong to no tensor");
  expect_error(make_file("{" + a + "[0,8]}," + b + "[12,20]}}", std::string(20, '\0')),
               "data buffer bytes [8, 12) belong to no tensor");
  expect_error(make_file("{" + a + "[0,8]}}", buf16), "data buffer has 8 trailing bytes that belong to no tensor");
  expect_error(make_file("{}", "x"), "1 trailing bytes");
  // An empty tensor inside another's bytes is an overlap too.
  expect_error(make_file("{" + a + "[0,8]}," + R"("e":{"dtype":"F32","shape":[0],"data_offsets":[4,4]}})", kEightBytes),
               "overlap");
  // Tensors stored out of name order, and empty ones at the boundaries, are fine.
  const SafeTensors ok = parse_safetensors(
      make_file("{" + b + "[0,8]}," + a + "[8,16]}," + R"("e":{"dtype":"U8","shape":[0],"data_offsets":[16,16]}})", "01234567abcdefgh"),
      "ok");
  EXPECT_EQ(ok.get("a").bytes, std::vector<uint8_t>({'a', 'b', 'c', 'd', 'e', 'f', 'g', 'h'}));
  EXPECT_EQ(ok.get("b").bytes[0], '0');
  EXPECT_EQ(ok.get("e").bytes.size(), 0u);
}

TEST(SafeTensorsMalformed, EveryTruncationIsAnError) {
  for (const std::string& file : {format_safetensors(sample()),
                                  read_file(fs::path(TG_TEST_DATA) / "safetensors/golden.safetensors")}) {
    ASSERT_NO_THROW(parse_safetensors(file, "whole"));
    for (size_t n = 0; n < file.size(); ++n)
      ASSERT_THROW(parse_safetensors(std::string_view(file).substr(0, n), "cut"), Error) << "prefix " << n;
  }
}

// Cheap in-test fuzzing: every single-byte change either parses or throws Error.
TEST(SafeTensorsMalformed, ByteFlipsNeverCrash) {
  SafeTensors st;
  st.tensors["w"] = Tensor::from_floats({2}, std::vector<float>{1, 2});
  st.metadata["k"] = "v";
  const std::string file = format_safetensors(st);
  size_t parsed = 0, rejected = 0;
  for (size_t i = 0; i < file.size(); ++i) {
    for (int v : {0x00, 0x20, 0x22, 0x2C, 0x30, 0x39, 0x5B, 0x5D, 0x7B, 0x7D, 0x80, 0xFF}) {
      std::string f = file;
      f[i] = static_cast<char>(v);
      try {
        parse_safetensors(f, "flip");
        ++parsed;
      } catch (const Error&) {
        ++rejected;
      }
    }
  }
  EXPECT_GT(rejected, 0u);
  EXPECT_GT(parsed, 0u);  // e.g. changes inside the data buffer
}
