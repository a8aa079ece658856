#include "handretarget/serve/hello.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "handretarget/core/errors.h"

namespace handretarget {

namespace {

std::uint64_t get_le(const std::byte* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::to_integer<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

void put_le(std::byte* p, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}

double get_f64(const std::byte* p) { return std::bit_cast<double>(get_le(p, 8)); }
void put_f64(std::byte* p, double v) { put_le(p, std::bit_cast<std::uint64_t>(v), 8); }

std::string hex_bytes(const std::byte* p, std::size_t n) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%s%02X", i ? " " : "", std::to_integer<unsigned>(p[i]));
    s += b;
  }
  return s;
}

std::string number(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

HelloParse refuse(HelloParse p, const std::string& field, const std::string& why) {
  p.state = HelloState::kRefused;
  p.field = field;
  p.reason = field + ": " + why;
  return p;
}

}  // namespace

const char* side_name(GloveSide s) {
  switch (s) {
    case GloveSide::kLeft: return "left";
    case GloveSide::kRight: return "right";
    case GloveSide::kUnspecified: break;
  }
  return "unspecified";
}

std::uint16_t HelloOptions::flags() const {
  return static_cast<std::uint16_t>((mirror ? kFlagMirror : 0) | (smooth ? kFlagSmooth : 0) |
                                    (timestamps ? kFlagTimestamps : 0));
}

PoseFilterOptions HelloOptions::filters() const {
  PoseFilterOptions f;
  f.mirror = mirror;
  f.smooth = smooth;
  if (smooth) {
    f.one_euro.min_cutoff_hz = min_cutoff_hz;
    f.one_euro.beta = beta;
  }
  return f;
}

bool is_hello_magic(const std::byte* bytes) {
  for (std::size_t i = 0; i < kMagicBytes; ++i) {
    if (std::to_integer<std::uint8_t>(bytes[i]) != kHelloMagic[i]) return false;
  }
  return true;
}

HelloParse parse_hello(std::span<const std::byte> bytes) {
  HelloParse p;
  // The magic is compared as far as it has arrived: a wrong byte is known before the rest.
  const std::size_t have = std::min(bytes.size(), kMagicBytes);
  for (std::size_t i = 0; i < have; ++i) {
    if (std::to_integer<std::uint8_t>(bytes[i]) == kHelloMagic[i]) continue;
    if (i < kMagicPrefixBytes) {
      p.state = HelloState::kNotHello;
      return p;
    }
    return refuse(p, "magic",
                  "the first bytes are " + hex_bytes(bytes.data(), have) +
                      ", a hello begins with 48 52 FF FF 67 6C 6F 76 (\"HR\", FF FF, \"glov\")");
  }
  if (bytes.size() < kHelloBytes) return p;  // kNeedMore
  const std::byte* b = bytes.data();
  const auto version = static_cast<std::uint16_t>(get_le(b + 8, 2));
  if (version != kProtocolVersion) {
    return refuse(p, "version", "version " + std::to_string(version) + " is not served: this server speaks version 2");
  }
  const auto flags = static_cast<std::uint16_t>(get_le(b + 10, 2));
  if ((flags & ~kKnownFlags) != 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "reserved bits 0x%04X are set (flags 0x%04X); only 0x%04X (mirror 1, smooth 2, timestamps 4) are defined",
                  static_cast<unsigned>(flags & ~kKnownFlags), static_cast<unsigned>(flags), static_cast<unsigned>(kKnownFlags));
    return refuse(p, "flags", buf);
  }
  p.options.mirror = (flags & kFlagMirror) != 0;
  p.options.smooth = (flags & kFlagSmooth) != 0;
  p.options.timestamps = (flags & kFlagTimestamps) != 0;
  const auto side = std::to_integer<std::uint8_t>(b[12]);
  if (side > 2) {
    return refuse(p, "side", "side " + std::to_string(side) + " is not one of 0 (unspecified), 1 (left), 2 (right)");
  }
  p.options.side = static_cast<GloveSide>(side);
  const auto rig = std::to_integer<std::uint8_t>(b[13]);
  if (rig != 0) {
    p.options.rig = rig;
    return refuse(p, "rig", "rig " + std::to_string(rig) +
                                " is not served: this server has no rigs and replies plain joint angles only (rig 0)");
  }
  if (get_le(b + 14, 2) != 0) return refuse(p, "reserved", "bytes 14..15 are " + hex_bytes(b + 14, 2) + ", they must be 00 00");
  p.options.min_cutoff_hz = get_f64(b + 16);
  p.options.beta = get_f64(b + 24);
  if (!p.options.smooth) {
    if (p.options.min_cutoff_hz != 0.0 || std::signbit(p.options.min_cutoff_hz)) {
      return refuse(p, "min_cutoff", number(p.options.min_cutoff_hz) + " with smoothing off: it must be 0 unless flag smooth (2) is set");
    }
    if (p.options.beta != 0.0 || std::signbit(p.options.beta)) {
      return refuse(p, "beta", number(p.options.beta) + " with smoothing off: it must be 0 unless flag smooth (2) is set");
    }
  } else {
    // Written so that NaN fails too; the ranges are OneEuroOptions' (pose_filter.h).
    if (!(p.options.min_cutoff_hz >= kMinCutoffLo && p.options.min_cutoff_hz <= kMinCutoffHi)) {
      return refuse(p, "min_cutoff", number(p.options.min_cutoff_hz) + " Hz is out of range: it must be in " +
                                         number(kMinCutoffLo) + ".." + number(kMinCutoffHi) + " Hz");
    }
    if (!(p.options.beta >= 0.0 && p.options.beta <= kBetaHi)) {
      return refuse(p, "beta", number(p.options.beta) + " is out of range: it must be in 0.." + number(kBetaHi) + " Hz per rad/s");
    }
  }
  p.state = HelloState::kAccepted;
  return p;
}

HelloParse truncated_hello(std::size_t n) {
  return refuse(HelloParse{}, "hello", "truncated: " + std::to_string(n) + " of " + std::to_string(kHelloBytes) +
                                           " bytes arrived before the connection ended or stalled");
}

HelloParse late_hello(std::uint64_t frames_before) {
  return refuse(HelloParse{}, "hello", "a hello must be the connection's first bytes; it came after " +
                                           std::to_string(frames_before) + " request frame(s)");
}

std::array<std::byte, kHelloBytes> encode_hello(const HelloOptions& o, std::uint16_t version, std::uint16_t extra_flags) {
  std::array<std::byte, kHelloBytes> b{};
  for (std::size_t i = 0; i < kMagicBytes; ++i) b[i] = static_cast<std::byte>(kHelloMagic[i]);
  put_le(b.data() + 8, version, 2);
  put_le(b.data() + 10, static_cast<std::uint16_t>(o.flags() | extra_flags), 2);
  b[12] = static_cast<std::byte>(o.side);
  b[13] = static_cast<std::byte>(o.rig);
  put_f64(b.data() + 16, o.min_cutoff_hz);
  put_f64(b.data() + 24, o.beta);
  return b;
}

std::vector<std::byte> encode_server_hello(const ServerHello& h) {
  const std::size_t text = std::min(h.text.size(), kMaxServerTextBytes);
  std::vector<std::byte> b(kServerHelloFixedBytes + text);
  for (std::size_t i = 0; i < kMagicBytes; ++i) b[i] = static_cast<std::byte>(kServerMagic[i]);
  put_le(b.data() + 8, kProtocolVersion, 2);
  b[10] = static_cast<std::byte>(h.accepted ? 0 : 1);
  b[11] = static_cast<std::byte>(h.status);
  put_le(b.data() + 12, h.n_angles, 2);
  put_le(b.data() + 14, h.options.flags(), 2);
  b[16] = static_cast<std::byte>(h.options.side);
  b[17] = static_cast<std::byte>(h.options.rig);
  put_le(b.data() + 18, text, 2);
  put_f64(b.data() + 20, h.options.min_cutoff_hz);
  put_f64(b.data() + 28, h.options.beta);
  std::memcpy(b.data() + kServerHelloFixedBytes, h.text.data(), text);
  return b;
}

std::size_t server_hello_size(std::span<const std::byte> bytes) {
  if (bytes.size() < kServerHelloFixedBytes) return 0;
  for (std::size_t i = 0; i < kMagicBytes; ++i) {
    if (std::to_integer<std::uint8_t>(bytes[i]) != kServerMagic[i]) return 0;
  }
  return kServerHelloFixedBytes + std::min<std::size_t>(get_le(bytes.data() + 18, 2), kMaxServerTextBytes);
}

ServerHello decode_server_hello(std::span<const std::byte> bytes) {
  const std::size_t n = server_hello_size(bytes);
  if (n == 0) throw ParseError("server hello: not a server message (bytes 0..7 are not 48 52 FF FF 73 65 72 76)");
  if (bytes.size() < n) throw ParseError("server hello: truncated: " + std::to_string(bytes.size()) + " of " + std::to_string(n) + " bytes");
  const std::byte* b = bytes.data();
  if (get_le(b + 8, 2) != kProtocolVersion) throw ParseError("server hello: version " + std::to_string(get_le(b + 8, 2)) + ", expected 2");
  ServerHello h;
  h.accepted = std::to_integer<std::uint8_t>(b[10]) == 0;
  h.status = std::to_integer<std::uint8_t>(b[11]);
  h.n_angles = static_cast<std::uint16_t>(get_le(b + 12, 2));
  const auto flags = static_cast<std::uint16_t>(get_le(b + 14, 2));
  h.options.mirror = (flags & kFlagMirror) != 0;
  h.options.smooth = (flags & kFlagSmooth) != 0;
  h.options.timestamps = (flags & kFlagTimestamps) != 0;
  h.options.side = static_cast<GloveSide>(std::to_integer<std::uint8_t>(b[16]));
  h.options.rig = std::to_integer<std::uint8_t>(b[17]);
  h.options.min_cutoff_hz = get_f64(b + 20);
  h.options.beta = get_f64(b + 28);
  h.text.assign(reinterpret_cast<const char*>(b + kServerHelloFixedBytes), n - kServerHelloFixedBytes);
  return h;
}

void encode_v2_reply(std::uint8_t status, std::span<const float> angles, std::byte* out) {
  out[0] = static_cast<std::byte>(status);
  out[1] = out[2] = out[3] = std::byte{0};
  encode_floats_le(angles, out + kReplyHeaderBytes);
}

void decode_v2_request(const std::byte* bytes, bool timestamps, RequestInputs& inputs, double& time_s) {
  if (timestamps) {
    time_s = get_f64(bytes);
    bytes += 8;
  } else {
    time_s = std::numeric_limits<double>::quiet_NaN();
  }
  inputs = decode_request(bytes);
}

void encode_v2_request(const RequestInputs& inputs, bool timestamps, double time_s, std::byte* out) {
  if (timestamps) {
    put_f64(out, time_s);
    out += 8;
  }
  encode_request(inputs, out);
}

}  // namespace handretarget
