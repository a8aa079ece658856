// The glove wire protocol as a pure codec: no sockets, no allocation after construction.
//
// A request is kRequestBytes = 16 bytes: 4 little-endian IEEE-754 float32 in model-input order
// (ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction). A reply is n_angles little-endian
// float32 joint angles in degrees, in layout order (27 floats = 108 bytes for 3 fingers, 45 floats
// = 180 bytes for 5). There is no header, length or version field: the published Unity client
// sends exactly these bytes. docs/wire-protocol.md has the byte table and the input policy.
//
// FrameAssembler turns an arbitrary sequence of byte chunks (split frames, 1-byte writes, many
// frames pipelined in one chunk) into whole request frames, with a fixed-size buffer.
// InputSanitizer applies the documented policy to decoded inputs so any 16 bytes give a
// well-defined model input: finite values clamped to [0, 1], NaN/±Inf replaced by the last valid
// value of that input on the stream (0 before any valid value).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace handretarget {

inline constexpr std::size_t kRequestBytes = 16;
inline constexpr std::size_t kRequestFloats = 4;
inline constexpr std::size_t kBytesPerFloat = 4;

// Bytes of one reply for a layout with n_angles angles.
constexpr std::size_t reply_bytes(int n_angles) {
  return static_cast<std::size_t>(n_angles) * kBytesPerFloat;
}

using RequestInputs = std::array<float, kRequestFloats>;

// Little-endian float32 <-> bytes, bit-exact for every bit pattern (NaN payloads included),
// whatever the host's byte order.
void encode_floats_le(std::span<const float> values, std::byte* out);
void decode_floats_le(const std::byte* in, std::span<float> values_out);

// bytes: kRequestBytes -> the 4 inputs, unsanitised.
RequestInputs decode_request(const std::byte* bytes);
void encode_request(const RequestInputs& inputs, std::byte* out);
// angles: n floats -> out: reply_bytes(n) bytes.
inline void encode_reply(std::span<const float> angles, std::byte* out) { encode_floats_le(angles, out); }
inline void decode_reply(const std::byte* in, std::span<float> angles_out) { decode_floats_le(in, angles_out); }

// Reassembles request frames from a byte stream. Bytes are written into prepare() (or copied
// with feed()), committed, and whole frames are popped with next(). At most kCapacity bytes are
// held; when the buffer is full the caller must pop frames before it can feed more, which is how
// the server applies backpressure to a client that sends faster than its replies drain.
class FrameAssembler {
 public:
  static constexpr std::size_t kCapacity = 4096;  // 256 frames
  static_assert(kCapacity % kRequestBytes == 0);

  // Writable space after the buffered bytes (compacts first); empty when full.
  std::span<std::byte> prepare();
  // Marks n bytes of the span from prepare() as received; n must not exceed its size.
  void commit(std::size_t n);
  // Copies as much of data as fits; returns how many bytes were taken.
  std::size_t feed(std::span<const std::byte> data);
  // Pops the next whole frame into inputs (unsanitised); false when fewer than 16 bytes wait.
  // Only for 16-byte frames (the default frame size).
  bool next(RequestInputs& inputs);
  // The next whole frame of frame_bytes() bytes, popped, or nullptr when fewer wait. The pointer
  // is valid until the next prepare(), feed() or clear().
  const std::byte* next_frame();
  // The buffered bytes, unpopped (the connection's first bytes, to look for a hello).
  std::span<const std::byte> peek() const { return {buf_.data() + begin_, buffered()}; }
  // Drops n buffered bytes from the front (n <= buffered()).
  void pop(std::size_t n);
  // Frame size from now on, 1..kCapacity (16 by default; 24 for v2 frames with the sender's time).
  void set_frame_bytes(std::size_t n);
  std::size_t frame_bytes() const { return frame_bytes_; }

  std::size_t buffered() const { return end_ - begin_; }
  std::size_t frames_ready() const { return buffered() / frame_bytes_; }
  bool full() const { return buffered() == kCapacity; }
  // Bytes of an incomplete frame at the end of the buffer (what a client sent of a frame so far).
  std::size_t partial_bytes() const { return buffered() % frame_bytes_; }
  void clear() { begin_ = end_ = 0; }

 private:
  std::array<std::byte, kCapacity> buf_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::size_t frame_bytes_ = kRequestBytes;
};

struct SanitizerCounts {
  std::uint64_t frames = 0;    // frames seen
  std::uint64_t clamped = 0;   // finite values outside [0, 1] clamped to the nearest bound
  std::uint64_t replaced = 0;  // NaN/±Inf values replaced by the last valid value (or 0)

  SanitizerCounts& operator+=(const SanitizerCounts& o) {
    frames += o.frames;
    clamped += o.clamped;
    replaced += o.replaced;
    return *this;
  }
};

// Per-stream input policy (one per connection). Finite values, denormals included, are clamped
// to [0, 1] (a denormal is already inside it and kept); NaN and ±Inf take the last valid value
// of the same input on this stream, 0 before any. The result is always finite and in [0, 1].
class InputSanitizer {
 public:
  // Applies the policy in place; returns how many of the 4 values were changed.
  int apply(RequestInputs& inputs);
  const SanitizerCounts& counts() const { return counts_; }
  const RequestInputs& last_valid() const { return last_valid_; }
  void reset() { *this = InputSanitizer{}; }

 private:
  RequestInputs last_valid_{0.0f, 0.0f, 0.0f, 0.0f};
  SanitizerCounts counts_;
};

}  // namespace handretarget
