// Protocol v2 of the glove wire protocol as a pure codec (no sockets): the client's optional
// hello, the server's hello reply (which is also the error message), and v2 request frames and
// replies. docs/wire-protocol.md has the byte tables.
//
// A connection whose first bytes are kHelloMagic speaks v2: its hello (kHelloBytes = 32) sets the
// connection's hand side, mirroring, smoothing and whether frames carry the sender's time. Any
// other first bytes are a v1 connection, served exactly as protocol.h describes. The magic's first
// four bytes, 48 52 FF FF, are a float32 NaN that no glove sends, and the server's messages start
// with the same four, which no v1 reply (finite angles) can.
//
// All multi-byte fields are little-endian; times are seconds; cut-offs Hz; beta Hz per rad/s.
// parse_hello never throws: a bad hello comes back as the field it failed on and a reason.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "handretarget/serve/pose_filter.h"
#include "handretarget/serve/protocol.h"

namespace handretarget {

inline constexpr std::size_t kMagicBytes = 8;
// "HR" FF FF "glov": the first bytes of a client's hello.
inline constexpr std::array<std::uint8_t, kMagicBytes> kHelloMagic = {0x48, 0x52, 0xFF, 0xFF, 0x67, 0x6C, 0x6F, 0x76};
// "HR" FF FF "serv": the first bytes of every server message (hello reply, error).
inline constexpr std::array<std::uint8_t, kMagicBytes> kServerMagic = {0x48, 0x52, 0xFF, 0xFF, 0x73, 0x65, 0x72, 0x76};
// Bytes 0..3 of both magics: a connection that starts with them is taken as a hello.
inline constexpr std::size_t kMagicPrefixBytes = 4;
inline constexpr std::uint16_t kProtocolVersion = 2;
inline constexpr std::size_t kHelloBytes = 32;  // two v1 frames: an old server answers it, not waits
inline constexpr std::size_t kServerHelloFixedBytes = 36;
inline constexpr std::size_t kMaxServerTextBytes = 1024;
// A v2 reply: kReplyHeaderBytes (status, 3 zero bytes) then the angles as in v1.
inline constexpr std::size_t kReplyHeaderBytes = 4;
// A v2 request with the sender's time: f64 seconds, then the 16 bytes of a v1 request.
inline constexpr std::size_t kTimedRequestBytes = 8 + kRequestBytes;

enum class GloveSide : std::uint8_t { kUnspecified = 0, kLeft = 1, kRight = 2 };
const char* side_name(GloveSide s);  // "unspecified", "left", "right"

// Bits of the hello's flags field (u16 at bytes 10..11); every other bit is reserved (0).
inline constexpr std::uint16_t kFlagMirror = 1u << 0;
inline constexpr std::uint16_t kFlagSmooth = 1u << 1;
inline constexpr std::uint16_t kFlagTimestamps = 1u << 2;
inline constexpr std::uint16_t kKnownFlags = kFlagMirror | kFlagSmooth | kFlagTimestamps;

// Bits of a v2 reply's status byte (and of the server hello's status byte: only kStatusUnfinished).
inline constexpr std::uint8_t kStatusOk = 0;
inline constexpr std::uint8_t kStatusClamped = 1u << 0;      // a finite input was outside [0, 1]
inline constexpr std::uint8_t kStatusNotFinite = 1u << 1;    // an input (or the sender's time) was NaN/Inf: last value held
inline constexpr std::uint8_t kStatusUnfinished = 1u << 2;   // the model is an unfinished training run's checkpoint
inline constexpr std::uint8_t kStatusReplyHeld = 1u << 3;    // the model's reply was not finite: the last good one is sent

struct HelloOptions {
  GloveSide side = GloveSide::kUnspecified;
  bool mirror = false;
  bool smooth = false;
  double min_cutoff_hz = 0.0;  // both 0 unless smooth
  double beta = 0.0;
  bool timestamps = false;  // frames are kTimedRequestBytes: sender's f64 time, then the inputs
  std::uint8_t rig = 0;     // 0: plain angles; the only value served

  std::uint16_t flags() const;
  std::size_t request_bytes() const { return timestamps ? kTimedRequestBytes : kRequestBytes; }
  // The pose filters these options mean (the One Euro speed cut-off is its default, 1 Hz).
  PoseFilterOptions filters() const;
};

enum class HelloState { kNeedMore, kNotHello, kAccepted, kRefused };

struct HelloParse {
  HelloState state = HelloState::kNeedMore;
  HelloOptions options;    // kAccepted
  std::string field;       // kRefused: the field that failed: magic, version, flags, side, rig, reserved, min_cutoff, beta
  std::string reason;      // kRefused: "<field>: what was wrong and what is accepted"
};

// The first bytes of a connection (any number) -> kNotHello (v1: they do not begin with the
// magic prefix), kNeedMore (a hello so far; fewer than kHelloBytes, or too few to tell), kAccepted
// or kRefused. Only the first kHelloBytes are read.
HelloParse parse_hello(std::span<const std::byte> bytes);
// The refusal for a connection that ended or stalled with only n (< kHelloBytes) hello bytes.
HelloParse truncated_hello(std::size_t n);
// The refusal for a hello that arrives after frames_before request frames.
HelloParse late_hello(std::uint64_t frames_before);
// True if bytes (at least kMagicBytes) begin with the whole kHelloMagic: a hello where a request
// frame was due.
bool is_hello_magic(const std::byte* bytes);

// options -> the kHelloBytes of a client's hello (for clients and tests; refused options are
// encoded as given, so tests can send them).
std::array<std::byte, kHelloBytes> encode_hello(const HelloOptions& options, std::uint16_t version = kProtocolVersion,
                                                std::uint16_t extra_flags = 0);

// The server's reply to a hello, and the message sent before closing on an error.
struct ServerHello {
  bool accepted = false;
  std::uint8_t status = kStatusOk;  // kStatusUnfinished when the model is unfinished
  std::uint16_t n_angles = 0;
  HelloOptions options;  // as accepted (refused: as far as they were read)
  std::string text;      // accepted: the model summary; refused: HelloParse::reason
};
// At most kServerHelloFixedBytes + kMaxServerTextBytes bytes (a longer text is cut).
std::vector<std::byte> encode_server_hello(const ServerHello& hello);
// bytes: at least kServerHelloFixedBytes -> how many bytes the whole message has (0 if the
// magic is wrong: not a server message).
std::size_t server_hello_size(std::span<const std::byte> bytes);
// A whole message (server_hello_size bytes) -> its fields; ParseError if it is not one.
ServerHello decode_server_hello(std::span<const std::byte> bytes);

constexpr std::size_t v2_reply_bytes(int n_angles) { return kReplyHeaderBytes + reply_bytes(n_angles); }
// status, angles -> out: v2_reply_bytes(angles.size()) bytes.
void encode_v2_reply(std::uint8_t status, std::span<const float> angles, std::byte* out);
// A v2 request frame (options.request_bytes() bytes) -> inputs and the sender's time (NaN
// without timestamps).
void decode_v2_request(const std::byte* bytes, bool timestamps, RequestInputs& inputs, double& time_s);
void encode_v2_request(const RequestInputs& inputs, bool timestamps, double time_s, std::byte* out);

}  // namespace handretarget
