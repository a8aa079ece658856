// Protocol v2 from bytes alone (no sockets): the client's hello, the server's hello reply, v2
// frames and replies, and the frame assembler with v2 frame sizes.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/protocol.h"

using namespace handretarget;

namespace {

std::vector<std::byte> bytes_of(std::initializer_list<unsigned> v) {
  std::vector<std::byte> out;
  for (unsigned b : v) out.push_back(static_cast<std::byte>(b));
  return out;
}

std::vector<std::byte> hello_bytes(const HelloOptions& o, std::uint16_t version = 2, std::uint16_t extra = 0) {
  const auto a = encode_hello(o, version, extra);
  return {a.begin(), a.end()};
}

HelloOptions smooth_left() {
  HelloOptions o;
  o.side = GloveSide::kLeft;
  o.mirror = true;
  o.smooth = true;
  o.min_cutoff_hz = 4.0;
  o.beta = 3.0;
  o.timestamps = true;
  return o;
}

}  // namespace

TEST_CASE("hello: hand-written bytes parse to their options", "[serve][protocol][hello]") {
  // magic "HR" FF FF "glov", version 2, flags 7 (mirror, smooth, timestamps), side 1 (left), rig 0,
  // reserved 0, min_cutoff 4.0 (0x4010000000000000), beta 0.5 (0x3FE0000000000000).
  const auto b = bytes_of({0x48, 0x52, 0xFF, 0xFF, 0x67, 0x6C, 0x6F, 0x76, 0x02, 0x00, 0x07, 0x00, 0x01, 0x00, 0x00, 0x00,
                           0, 0, 0, 0, 0, 0, 0x10, 0x40, 0, 0, 0, 0, 0, 0, 0xE0, 0x3F});
  REQUIRE(b.size() == kHelloBytes);
  const HelloParse p = parse_hello(b);
  REQUIRE(p.state == HelloState::kAccepted);
  CHECK(p.options.side == GloveSide::kLeft);
  CHECK(p.options.mirror);
  CHECK(p.options.smooth);
  CHECK(p.options.timestamps);
  CHECK(p.options.min_cutoff_hz == 4.0);
  CHECK(p.options.beta == 0.5);
  CHECK(p.options.request_bytes() == 24);
  const PoseFilterOptions f = p.options.filters();
  CHECK(f.smooth);
  CHECK(f.mirror);
  CHECK(f.one_euro.min_cutoff_hz == 4.0);
  CHECK(f.one_euro.beta == 0.5);
  CHECK(f.one_euro.d_cutoff_hz == 1.0);
  HelloOptions o = p.options;
  CHECK(hello_bytes(o) == b);
  // Trailing bytes (the first frames, pipelined behind the hello) are not read.
  auto longer = b;
  longer.resize(100, std::byte{0x7F});
  CHECK(parse_hello(longer).state == HelloState::kAccepted);
}

TEST_CASE("hello: plain options (all off) round-trip, and every shorter prefix needs more", "[serve][protocol][hello]") {
  HelloOptions o;
  o.side = GloveSide::kRight;
  const auto b = hello_bytes(o);
  CHECK(std::to_integer<int>(b[12]) == 2);
  for (std::size_t n = 0; n < kHelloBytes; ++n) {
    INFO(n << " bytes");
    CHECK(parse_hello(std::span<const std::byte>(b.data(), n)).state == HelloState::kNeedMore);
  }
  const HelloParse p = parse_hello(b);
  REQUIRE(p.state == HelloState::kAccepted);
  CHECK(p.options.side == GloveSide::kRight);
  CHECK(!p.options.mirror);
  CHECK(!p.options.smooth);
  CHECK(!p.options.timestamps);
  CHECK(p.options.request_bytes() == 16);
  CHECK(std::string(side_name(p.options.side)) == "right");
}

TEST_CASE("hello: v1 first frames are not hellos", "[serve][protocol][hello]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 1000; ++i) {
    std::vector<std::byte> f(kRequestBytes);
    encode_request({u(rng), u(rng), u(rng), u(rng)}, f.data());
    CHECK(parse_hello(f).state == HelloState::kNotHello);
  }
  // A NaN first input that is not the magic's (the default quiet NaN 0x7FC00000) is a v1 frame.
  std::vector<std::byte> nan(kRequestBytes);
  encode_request({std::numeric_limits<float>::quiet_NaN(), 0, 0, 0}, nan.data());
  CHECK(parse_hello(nan).state == HelloState::kNotHello);
  // Told from the first byte that differs from 48 52 FF FF.
  CHECK(parse_hello(bytes_of({0x48, 0x52, 0xFF, 0xFE})).state == HelloState::kNotHello);
  CHECK(parse_hello(bytes_of({0x00})).state == HelloState::kNotHello);
  CHECK(parse_hello(bytes_of({0x48, 0x52})).state == HelloState::kNeedMore);
}

TEST_CASE("hello: each bad field is refused naming it", "[serve][protocol][hello]") {
  const auto refused = [](const std::vector<std::byte>& b, const std::string& field) {
    const HelloParse p = parse_hello(b);
    INFO(p.reason);
    CHECK(p.state == HelloState::kRefused);
    CHECK(p.field == field);
    CHECK_THAT(p.reason, Catch::StartsWith(field + ": "));
    return p.reason;
  };
  HelloOptions plain;
  SECTION("magic: the prefix is a hello's, bytes 4..7 are not; known at the first wrong byte") {
    auto b = hello_bytes(plain);
    b[5] = std::byte{0x00};
    CHECK_THAT(refused(b, "magic"), Catch::Contains("48 52 FF FF 67 00") && Catch::Contains("48 52 FF FF 67 6C 6F 76"));
    CHECK(parse_hello(std::span<const std::byte>(b.data(), 6)).state == HelloState::kRefused);
    CHECK(parse_hello(std::span<const std::byte>(b.data(), 5)).state == HelloState::kNeedMore);
  }
  SECTION("version") {
    CHECK_THAT(refused(hello_bytes(plain, 1), "version"), Catch::Contains("version 1") && Catch::Contains("version 2"));
    CHECK_THAT(refused(hello_bytes(plain, 3), "version"), Catch::Contains("version 3"));
    CHECK_THAT(refused(hello_bytes(plain, 0x0200), "version"), Catch::Contains("512"));
  }
  SECTION("flags: every reserved bit") {
    for (int bit = 3; bit < 16; ++bit) {
      INFO("bit " << bit);
      refused(hello_bytes(plain, 2, static_cast<std::uint16_t>(1u << bit)), "flags");
    }
    CHECK_THAT(refused(hello_bytes(plain, 2, 0x8000), "flags"), Catch::Contains("0x8000"));
  }
  SECTION("side") {
    auto b = hello_bytes(plain);
    b[12] = std::byte{3};
    CHECK_THAT(refused(b, "side"), Catch::Contains("side 3"));
  }
  SECTION("rig: reserved until the server has rigs") {
    HelloOptions o;
    o.rig = 1;
    CHECK_THAT(refused(hello_bytes(o), "rig"), Catch::Contains("not served") && Catch::Contains("rig 0"));
  }
  SECTION("reserved bytes 14..15") {
    auto b = hello_bytes(plain);
    b[15] = std::byte{1};
    CHECK_THAT(refused(b, "reserved"), Catch::Contains("00 01"));
  }
  SECTION("smoothing parameters out of range") {
    HelloOptions o = smooth_left();
    for (double v : {0.0, -1.0, 1e-4, 1000.5, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      o.min_cutoff_hz = v;
      INFO("min_cutoff " << v);
      CHECK_THAT(refused(hello_bytes(o), "min_cutoff"), Catch::Contains("0.001..1000"));
    }
    o.min_cutoff_hz = 1.0;
    for (double v : {-0.1, 1001.0, std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
      o.beta = v;
      INFO("beta " << v);
      CHECK_THAT(refused(hello_bytes(o), "beta"), Catch::Contains("0..1000"));
    }
    o.beta = 1000.0;
    o.min_cutoff_hz = 1e-3;
    CHECK(parse_hello(hello_bytes(o)).state == HelloState::kAccepted);  // the bounds themselves
  }
  SECTION("smoothing parameters without smoothing") {
    HelloOptions o;
    o.min_cutoff_hz = 4.0;
    CHECK_THAT(refused(hello_bytes(o), "min_cutoff"), Catch::Contains("smoothing off"));
    o.min_cutoff_hz = 0.0;
    o.beta = -0.0;
    CHECK_THAT(refused(hello_bytes(o), "beta"), Catch::Contains("smoothing off"));
  }
}

TEST_CASE("hello: truncated and late hellos have their own refusals", "[serve][protocol][hello]") {
  const HelloParse t = truncated_hello(20);
  CHECK(t.state == HelloState::kRefused);
  CHECK(t.field == "hello");
  CHECK_THAT(t.reason, Catch::Contains("20 of 32 bytes"));
  const HelloParse l = late_hello(7);
  CHECK(l.field == "hello");
  CHECK_THAT(l.reason, Catch::Contains("first bytes") && Catch::Contains("after 7 request frame"));
  auto b = hello_bytes(HelloOptions{});
  CHECK(is_hello_magic(b.data()));
  b[7] = std::byte{0};
  CHECK(!is_hello_magic(b.data()));
}

TEST_CASE("server hello: hand-checked bytes and a round trip", "[serve][protocol][hello]") {
  ServerHello h;
  h.accepted = true;
  h.status = kStatusUnfinished;
  h.n_angles = 45;
  h.options = smooth_left();
  h.text = "fcnn";
  const auto b = encode_server_hello(h);
  REQUIRE(b.size() == kServerHelloFixedBytes + 4);
  const auto head = bytes_of({0x48, 0x52, 0xFF, 0xFF, 0x73, 0x65, 0x72, 0x76, 0x02, 0x00, 0x00, 0x04, 45, 0x00, 0x07, 0x00,
                              0x01, 0x00, 0x04, 0x00, 0, 0, 0, 0, 0, 0, 0x10, 0x40, 0, 0, 0, 0, 0, 0, 0x08, 0x40});
  CHECK(std::vector<std::byte>(b.begin(), b.begin() + kServerHelloFixedBytes) == head);
  CHECK(std::memcmp(b.data() + kServerHelloFixedBytes, "fcnn", 4) == 0);
  CHECK(server_hello_size(b) == b.size());
  const ServerHello d = decode_server_hello(b);
  CHECK(d.accepted);
  CHECK(d.status == kStatusUnfinished);
  CHECK(d.n_angles == 45);
  CHECK(d.options.side == GloveSide::kLeft);
  CHECK(d.options.flags() == 7);
  CHECK(d.options.min_cutoff_hz == 4.0);
  CHECK(d.options.beta == 3.0);
  CHECK(d.text == "fcnn");
  // Refused, with a text longer than the cap: cut to kMaxServerTextBytes.
  h.accepted = false;
  h.text = std::string(5000, 'x');
  const auto r = encode_server_hello(h);
  CHECK(r.size() == kServerHelloFixedBytes + kMaxServerTextBytes);
  CHECK(std::to_integer<int>(r[10]) == 1);
  CHECK(!decode_server_hello(r).accepted);
  // Not a server message: a v1 reply (finite floats) or a short read.
  std::vector<std::byte> v1(180);
  encode_reply(std::vector<float>(45, 12.5f), v1.data());
  CHECK(server_hello_size(v1) == 0);
  CHECK_THROWS_AS(decode_server_hello(v1), ParseError);
  CHECK_THROWS_WITH(decode_server_hello(std::span<const std::byte>(b.data(), b.size() - 1)), Catch::Contains("truncated"));
}

TEST_CASE("v2 replies and requests: status byte, zero padding, timestamped frames", "[serve][protocol][hello]") {
  const std::vector<float> angles = {1.0f, -90.0f};
  std::vector<std::byte> out(v2_reply_bytes(2));
  REQUIRE(out.size() == 12);
  encode_v2_reply(kStatusClamped | kStatusUnfinished, angles, out.data());
  CHECK(out == bytes_of({0x05, 0, 0, 0, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0xb4, 0xc2}));
  CHECK(v2_reply_bytes(45) == 184);
  std::vector<std::byte> req(kTimedRequestBytes);
  encode_v2_request({0.25f, 0.5f, 0.75f, 0.125f}, true, 1.5, req.data());
  // 1.5 = 0x3FF8000000000000, then the v1 request bytes.
  CHECK(req == bytes_of({0, 0, 0, 0, 0, 0, 0xF8, 0x3F, 0, 0, 0x80, 0x3e, 0, 0, 0, 0x3f, 0, 0, 0x40, 0x3f, 0, 0, 0, 0x3e}));
  RequestInputs in;
  double t = 0;
  decode_v2_request(req.data(), true, in, t);
  CHECK(t == 1.5);
  CHECK(in == RequestInputs{0.25f, 0.5f, 0.75f, 0.125f});
  decode_v2_request(req.data() + 8, false, in, t);
  CHECK(std::isnan(t));
  CHECK(in[3] == 0.125f);
}

TEST_CASE("frame assembler: 24-byte frames after a 32-byte hello, split anywhere", "[serve][protocol][hello]") {
  std::vector<std::byte> stream = hello_bytes(smooth_left());
  for (int i = 0; i < 20; ++i) {
    std::byte f[kTimedRequestBytes];
    encode_v2_request({0.01f * static_cast<float>(i), 0, 0, 1}, true, 0.05 * i, f);
    stream.insert(stream.end(), f, f + kTimedRequestBytes);
  }
  for (std::size_t chunk : {1u, 7u, 24u, 1000u}) {
    INFO("chunk " << chunk);
    FrameAssembler a;
    bool hello_done = false;
    int frames = 0;
    for (std::size_t pos = 0; pos < stream.size();) {
      pos += a.feed(std::span<const std::byte>(stream.data() + pos, std::min(chunk, stream.size() - pos)));
      if (!hello_done) {
        const HelloParse p = parse_hello(a.peek());
        if (p.state == HelloState::kNeedMore) continue;
        REQUIRE(p.state == HelloState::kAccepted);
        a.pop(kHelloBytes);
        a.set_frame_bytes(p.options.request_bytes());
        hello_done = true;
      }
      while (const std::byte* f = a.next_frame()) {
        RequestInputs in;
        double t = 0;
        decode_v2_request(f, true, in, t);
        CHECK(t == 0.05 * frames);
        CHECK(in[0] == 0.01f * static_cast<float>(frames));
        ++frames;
      }
    }
    CHECK(frames == 20);
    CHECK(a.partial_bytes() == 0);
  }
}
