// The wire codec from bytes alone: no sockets.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/serve/protocol.h"

using namespace handretarget;

namespace {

std::vector<std::byte> bytes_of(std::initializer_list<unsigned> v) {
  std::vector<std::byte> out;
  for (unsigned b : v) out.push_back(static_cast<std::byte>(b));
  return out;
}

std::vector<std::byte> frames_bytes(const std::vector<RequestInputs>& frames) {
  std::vector<std::byte> out(frames.size() * kRequestBytes);
  for (std::size_t i = 0; i < frames.size(); ++i) encode_request(frames[i], out.data() + i * kRequestBytes);
  return out;
}

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

}  // namespace

TEST_CASE("requests decode little-endian float32 from known bytes", "[serve][protocol]") {
  // 1.0f = 0x3f800000, 0.5f = 0x3f000000, -2.0f = 0xc0000000, 0.25f = 0x3e800000
  const auto b = bytes_of({0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x00, 0xc0, 0x00, 0x00, 0x80, 0x3e});
  const RequestInputs in = decode_request(b.data());
  CHECK(in[0] == 1.0f);
  CHECK(in[1] == 0.5f);
  CHECK(in[2] == -2.0f);
  CHECK(in[3] == 0.25f);
  std::vector<std::byte> back(16);
  encode_request(in, back.data());
  CHECK(back == b);
}

TEST_CASE("replies encode each angle as 4 little-endian bytes in order", "[serve][protocol]") {
  const std::vector<float> angles = {1.0f, -90.0f, 180.0f};  // 0x3f800000, 0xc2b40000, 0x43340000
  std::vector<std::byte> out(reply_bytes(3));
  encode_reply(angles, out.data());
  CHECK(out == bytes_of({0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0xb4, 0xc2, 0x00, 0x00, 0x34, 0x43}));
  CHECK(reply_bytes(27) == 108);
  CHECK(reply_bytes(45) == 180);
  std::vector<float> back(3);
  decode_reply(out.data(), back);
  CHECK(back == angles);
}

TEST_CASE("every bit pattern round-trips, NaN payloads included", "[serve][protocol]") {
  std::mt19937 rng(5);
  for (int i = 0; i < 2000; ++i) {
    std::byte raw[16];
    for (auto& x : raw) x = static_cast<std::byte>(rng() & 0xff);
    const RequestInputs in = decode_request(raw);
    std::byte again[16];
    encode_request(in, again);
    REQUIRE(std::memcmp(raw, again, 16) == 0);
  }
}

TEST_CASE("FrameAssembler: a split frame completes only at byte 16", "[serve][protocol]") {
  FrameAssembler a;
  const auto b = frames_bytes({{0.1f, 0.2f, 0.3f, 0.4f}});
  RequestInputs out;
  CHECK(a.feed({b.data(), 10}) == 10);
  CHECK_FALSE(a.next(out));
  CHECK(a.partial_bytes() == 10);
  CHECK(a.feed({b.data() + 10, 6}) == 6);
  REQUIRE(a.next(out));
  CHECK(out == RequestInputs{0.1f, 0.2f, 0.3f, 0.4f});
  CHECK_FALSE(a.next(out));
  CHECK(a.buffered() == 0);
}

TEST_CASE("FrameAssembler: byte-at-a-time gives the same frames", "[serve][protocol]") {
  std::vector<RequestInputs> frames;
  for (int i = 0; i < 50; ++i) frames.push_back({i * 0.01f, 1.0f - i * 0.01f, 0.5f, i * 0.02f});
  const auto b = frames_bytes(frames);
  FrameAssembler a;
  std::vector<RequestInputs> got;
  for (std::size_t i = 0; i < b.size(); ++i) {
    REQUIRE(a.feed({b.data() + i, 1}) == 1);
    RequestInputs f;
    while (a.next(f)) got.push_back(f);
    CHECK(got.size() == (i + 1) / 16);
  }
  CHECK(got == frames);
}

TEST_CASE("FrameAssembler: 100 pipelined frames in one chunk come out in order", "[serve][protocol]") {
  std::vector<RequestInputs> frames;
  for (int i = 0; i < 100; ++i) frames.push_back({i / 100.0f, 0.0f, 1.0f, 0.25f});
  const auto b = frames_bytes(frames);
  FrameAssembler a;
  REQUIRE(a.feed(b) == b.size());
  CHECK(a.frames_ready() == 100);
  std::vector<RequestInputs> got;
  RequestInputs f;
  while (a.next(f)) got.push_back(f);
  CHECK(got == frames);
}

TEST_CASE("FrameAssembler: random chunking equals the one-chunk result", "[serve][protocol]") {
  std::mt19937 rng(11);
  std::vector<RequestInputs> frames;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 1000; ++i) frames.push_back({u(rng), u(rng), u(rng), u(rng)});
  const auto b = frames_bytes(frames);
  FrameAssembler a;
  std::vector<RequestInputs> got;
  std::size_t pos = 0;
  while (pos < b.size()) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 700, b.size() - pos);
    std::size_t taken = 0;
    while (taken < n) {
      taken += a.feed({b.data() + pos + taken, n - taken});
      RequestInputs f;
      while (a.next(f)) got.push_back(f);
    }
    pos += n;
  }
  CHECK(got == frames);
}

TEST_CASE("FrameAssembler: the buffer is bounded and refuses bytes when full", "[serve][protocol]") {
  FrameAssembler a;
  std::vector<std::byte> big(FrameAssembler::kCapacity + 100, std::byte{0});
  CHECK(a.feed(big) == FrameAssembler::kCapacity);
  CHECK(a.full());
  CHECK(a.prepare().empty());
  CHECK(a.feed(big) == 0);
  RequestInputs f;
  REQUIRE(a.next(f));
  CHECK(a.prepare().size() == kRequestBytes);  // compaction frees exactly the popped frame
  CHECK(a.feed(big) == kRequestBytes);
  a.clear();
  CHECK(a.buffered() == 0);
}

TEST_CASE("InputSanitizer: clamp finite values, replace non-finite by the last valid", "[serve][protocol]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float denorm = std::numeric_limits<float>::denorm_min();
  InputSanitizer s;

  SECTION("before any valid value, non-finite becomes 0") {
    RequestInputs in{nan, inf, -inf, 0.5f};
    CHECK(s.apply(in) == 3);
    CHECK(in == RequestInputs{0.0f, 0.0f, 0.0f, 0.5f});
    CHECK(s.counts().replaced == 3);
    CHECK(s.counts().clamped == 0);
  }
  SECTION("out-of-range finite values clamp; denormals are kept") {
    RequestInputs in{-1.0f, 2.0f, 1e30f, denorm};
    CHECK(s.apply(in) == 3);
    CHECK(in[0] == 0.0f);
    CHECK(in[1] == 1.0f);
    CHECK(in[2] == 1.0f);
    CHECK(same_bits(in[3], denorm));
    CHECK(s.counts().clamped == 3);
    RequestInputs neg{-denorm, -1e30f, 0.0f, 1.0f};
    s.apply(neg);
    CHECK(neg == RequestInputs{0.0f, 0.0f, 0.0f, 1.0f});
  }
  SECTION("non-finite takes the previous frame's (clamped) value of the same input") {
    RequestInputs a{0.25f, 3.0f, 0.75f, 0.125f};
    s.apply(a);
    RequestInputs b{nan, -inf, 0.5f, inf};
    CHECK(s.apply(b) == 3);
    CHECK(b == RequestInputs{0.25f, 1.0f, 0.5f, 0.125f});
    RequestInputs c{nan, nan, nan, nan};
    s.apply(c);
    CHECK(c == RequestInputs{0.25f, 1.0f, 0.5f, 0.125f});
    CHECK(s.counts().frames == 3);
    CHECK(s.counts().replaced == 7);
    CHECK(s.counts().clamped == 1);
  }
  SECTION("any 16 bytes give inputs in [0, 1]") {
    std::mt19937 rng(3);
    for (int i = 0; i < 5000; ++i) {
      std::byte raw[16];
      for (auto& x : raw) x = static_cast<std::byte>(rng() & 0xff);
      RequestInputs in = decode_request(raw);
      s.apply(in);
      for (float v : in) REQUIRE((std::isfinite(v) && v >= 0.0f && v <= 1.0f));
    }
  }
}
