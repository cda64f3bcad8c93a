// Test helpers for the recording tests: a message type with every field type reflect.h supports,
// seeded random values of it, bit-exact comparison, and file helpers.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "topspin/mcap.h"
#include "topspin/message.h"

namespace topspin::test {

enum class Mode : int { kIdle = 0, kTracking = 1, kHitting = 7 };

struct Inner {
  double a = 0;
  std::string tag;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("a", s.a, "m");
    v("tag", s.tag);
  }
};

// Every field type of reflect.h: bool, integers (signed, unsigned, 8..64 bit), float, double,
// string, enum, Time, Duration, Eigen 2-/3-vectors, other fixed matrices (double and float),
// quaternion, std::vector (numbers and structs), std::array, std::optional (set and empty),
// SharedBytes, nested structs.
struct AllFields {
  static constexpr std::string_view kTypeName = "test.AllFields";
  static constexpr std::string_view kDoc = "Every field type of reflect.h.";
  bool flag = false;
  std::int8_t i8 = 0;
  std::uint8_t u8 = 0;
  std::int32_t i32 = 0;
  std::uint32_t u32 = 0;
  std::int64_t i64 = 0;
  std::uint64_t u64 = 0;
  float f32 = 0;
  double f64 = 0;
  std::string text;
  Mode mode = Mode::kIdle;
  Time when;
  Duration span;
  Eigen::Vector2d v2 = Eigen::Vector2d::Zero();
  Eigen::Vector3d v3 = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> m66 = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<float, 2, 3> m23f = Eigen::Matrix<float, 2, 3>::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  std::vector<double> samples;
  std::vector<Inner> inners;
  std::array<int, 3> triple{};
  std::optional<double> maybe;
  std::optional<Inner> maybe_inner;
  SharedBytes blob;
  Inner inner;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("flag", s.flag);
    v("i8", s.i8);
    v("u8", s.u8);
    v("i32", s.i32);
    v("u32", s.u32);
    v("i64", s.i64);
    v("u64", s.u64);
    v("f32", s.f32);
    v("f64", s.f64, "m/s");
    v("text", s.text);
    v("mode", s.mode);
    v("when", s.when);
    v("span", s.span);
    v("v2", s.v2);
    v("v3", s.v3, "m, table frame");
    v("m66", s.m66);
    v("m23f", s.m23f);
    v("q", s.q);
    v("samples", s.samples);
    v("inners", s.inners);
    v("triple", s.triple);
    v("maybe", s.maybe);
    v("maybe_inner", s.maybe_inner);
    v("blob", s.blob);
    v("inner", s.inner);
  }
};

// A double from random bits (any finite value: denormals, huge, tiny, negative zero).
inline double random_finite_double(std::mt19937_64& rng) {
  for (;;) {
    const double d = std::bit_cast<double>(rng());
    if (std::isfinite(d)) return d;
  }
}

inline AllFields random_all_fields(std::mt19937_64& rng, int i) {
  std::uniform_int_distribution<int> small(0, 5);
  AllFields m;
  m.flag = (rng() & 1) != 0;
  m.i8 = static_cast<std::int8_t>(rng());
  m.u8 = static_cast<std::uint8_t>(rng());
  m.i32 = static_cast<std::int32_t>(rng());
  m.u32 = static_cast<std::uint32_t>(rng());
  m.i64 = static_cast<std::int64_t>(rng());
  m.u64 = rng();
  for (;;) {
    m.f32 = std::bit_cast<float>(static_cast<std::uint32_t>(rng()));
    if (std::isfinite(m.f32)) break;
  }
  static const double specials[] = {0.0, -0.0, 1.0 / 3.0, 0.1, 1e-310, -4.9406564584124654e-324,
                                    std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                                    std::numeric_limits<double>::min(), 2.74};
  m.f64 = (i % 3 == 0) ? specials[(i / 3) % 10] : random_finite_double(rng);
  m.text = "msg " + std::to_string(i) + " \xc3\xa4\"quoted\",comma\nline\t\\ \xe2\x82\xac";
  static const Mode modes[] = {Mode::kIdle, Mode::kTracking, Mode::kHitting};
  m.mode = modes[i % 3];
  m.when = Time{static_cast<std::int64_t>(rng() >> 1)};
  m.span = Duration{-static_cast<std::int64_t>(rng() >> 2)};
  m.v2 = {random_finite_double(rng), random_finite_double(rng)};
  m.v3 = {random_finite_double(rng), 1.37, -0.0};
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) m.m66(r, c) = random_finite_double(rng);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) m.m23f(r, c) = static_cast<float>(std::uniform_real_distribution<double>(-1, 1)(rng));
  m.q = Eigen::Quaterniond(random_finite_double(rng), 0.5, -0.25, 1e-300);
  const int n = small(rng);
  for (int k = 0; k < n; ++k) m.samples.push_back(random_finite_double(rng));
  const int n_inner = small(rng);
  for (int k = 0; k < n_inner; ++k) m.inners.push_back(Inner{random_finite_double(rng), "in" + std::to_string(k)});
  m.triple = {static_cast<int>(rng()), -1, i};
  if (i % 2) m.maybe = random_finite_double(rng);
  if (i % 4 == 1) m.maybe_inner = Inner{0.25, "set"};
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(small(rng) * 7 + (i % 3)));
  for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
  m.blob = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  m.inner = Inner{random_finite_double(rng), "inner"};
  return m;
}

inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
inline bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

// Field-by-field, bit-exact for floating point.
inline void expect_same(const AllFields& a, const AllFields& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.flag, b.flag);
  EXPECT_EQ(a.i8, b.i8);
  EXPECT_EQ(a.u8, b.u8);
  EXPECT_EQ(a.i32, b.i32);
  EXPECT_EQ(a.u32, b.u32);
  EXPECT_EQ(a.i64, b.i64);
  EXPECT_EQ(a.u64, b.u64);
  EXPECT_TRUE(same_bits(a.f32, b.f32)) << a.f32 << " vs " << b.f32;
  EXPECT_TRUE(same_bits(a.f64, b.f64)) << a.f64 << " vs " << b.f64;
  EXPECT_EQ(a.text, b.text);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.when, b.when);
  EXPECT_EQ(a.span, b.span);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(same_bits(a.v2(i), b.v2(i)));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a.v3(i), b.v3(i)));
  for (int i = 0; i < 36; ++i) EXPECT_TRUE(same_bits(a.m66(i), b.m66(i))) << "m66[" << i << "]";
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(same_bits(a.m23f(i), b.m23f(i)));
  EXPECT_TRUE(same_bits(a.q.x(), b.q.x()) && same_bits(a.q.y(), b.q.y()) && same_bits(a.q.z(), b.q.z()) &&
              same_bits(a.q.w(), b.q.w()));
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) EXPECT_TRUE(same_bits(a.samples[i], b.samples[i]));
  ASSERT_EQ(a.inners.size(), b.inners.size());
  for (std::size_t i = 0; i < a.inners.size(); ++i) {
    EXPECT_TRUE(same_bits(a.inners[i].a, b.inners[i].a));
    EXPECT_EQ(a.inners[i].tag, b.inners[i].tag);
  }
  EXPECT_EQ(a.triple, b.triple);
  ASSERT_EQ(a.maybe.has_value(), b.maybe.has_value());
  if (a.maybe) EXPECT_TRUE(same_bits(*a.maybe, *b.maybe));
  ASSERT_EQ(a.maybe_inner.has_value(), b.maybe_inner.has_value());
  if (a.maybe_inner) EXPECT_EQ(a.maybe_inner->tag, b.maybe_inner->tag);
  ASSERT_TRUE(a.blob && b.blob);
  EXPECT_EQ(*a.blob, *b.blob);
  EXPECT_TRUE(same_bits(a.inner.a, b.inner.a));
  EXPECT_EQ(a.inner.tag, b.inner.tag);
}

// A fresh scratch folder under the build tree for one test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path p = std::filesystem::path(TOPSPIN_BINARY_DIR) / "test-scratch" / "recording" /
                            (std::string(info ? info->test_suite_name() : "x") + "." + (info ? info->name() : "y")) /
                            name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
inline void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// ---- raw MCAP records, for hand-made files (as other writers lay them out) -------------------------------------------------
inline void u16(std::string& o, std::uint16_t v) { for (int i = 0; i < 2; ++i) o.push_back(char((v >> (8 * i)) & 0xFF)); }
inline void u32(std::string& o, std::uint32_t v) { for (int i = 0; i < 4; ++i) o.push_back(char((v >> (8 * i)) & 0xFF)); }
inline void u64(std::string& o, std::uint64_t v) { for (int i = 0; i < 8; ++i) o.push_back(char((v >> (8 * i)) & 0xFF)); }
inline void str(std::string& o, const std::string& s) {
  u32(o, static_cast<std::uint32_t>(s.size()));
  o += s;
}
inline std::string record(std::uint8_t op, const std::string& content) {
  std::string o(1, char(op));
  u64(o, content.size());
  return o + content;
}
inline std::string magic() { return std::string(reinterpret_cast<const char*>(mcap::kMagic.data()), 8); }
// Header record of a file written by `library`.
inline std::string header_record(const std::string& library = "hand-made") {
  std::string c;
  str(c, "");
  str(c, library);
  return record(0x01, c);
}
inline std::string schema_record(std::uint16_t id, const std::string& name, const std::string& data) {
  std::string c;
  u16(c, id);
  str(c, name);
  str(c, "jsonschema");
  str(c, data);
  return record(0x03, c);
}
inline std::string channel_record(std::uint16_t id, std::uint16_t schema, const std::string& topic) {
  std::string c;
  u16(c, id);
  u16(c, schema);
  str(c, topic);
  str(c, "json");
  u32(c, 0);  // empty metadata map
  return record(0x04, c);
}
inline std::string message_record(std::uint16_t channel, std::uint32_t seq, std::uint64_t t, const std::string& data) {
  std::string c;
  u16(c, channel);
  u32(c, seq);
  u64(c, t);
  u64(c, t);
  return record(0x05, c + data);
}
// Data End (CRC 0: not computed) + Footer without summary + magic.
inline std::string unindexed_end() {
  std::string de;
  u32(de, 0);
  std::string f;
  u64(f, 0);
  u64(f, 0);
  u32(f, 0);
  return record(0x0F, de) + record(0x02, f) + magic();
}

}  // namespace topspin::test
