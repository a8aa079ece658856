#include "handretarget/serve/protocol.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>

namespace handretarget {

void encode_floats_le(std::span<const float> values, std::byte* out) {
  // Shifts instead of memcpy so big-endian hosts write the same bytes; compilers turn this
  // into plain stores on little-endian ones.
  for (float v : values) {
    const auto u = std::bit_cast<std::uint32_t>(v);
    out[0] = static_cast<std::byte>(u & 0xffu);
    out[1] = static_cast<std::byte>((u >> 8) & 0xffu);
    out[2] = static_cast<std::byte>((u >> 16) & 0xffu);
    out[3] = static_cast<std::byte>(u >> 24);
    out += kBytesPerFloat;
  }
}

void decode_floats_le(const std::byte* in, std::span<float> values_out) {
  for (float& v : values_out) {
    const std::uint32_t u = std::to_integer<std::uint32_t>(in[0]) |
                            (std::to_integer<std::uint32_t>(in[1]) << 8) |
                            (std::to_integer<std::uint32_t>(in[2]) << 16) |
                            (std::to_integer<std::uint32_t>(in[3]) << 24);
    v = std::bit_cast<float>(u);
    in += kBytesPerFloat;
  }
}

RequestInputs decode_request(const std::byte* bytes) {
  RequestInputs r;
  decode_floats_le(bytes, r);
  return r;
}

void encode_request(const RequestInputs& inputs, std::byte* out) { encode_floats_le(inputs, out); }

std::span<std::byte> FrameAssembler::prepare() {
  // Frames are popped from the front, so the unread bytes are usually fewer than one frame;
  // moving them to the front keeps the whole capacity usable without a ring buffer.
  if (begin_ > 0) {
    const std::size_t n = buffered();
    std::memmove(buf_.data(), buf_.data() + begin_, n);
    begin_ = 0;
    end_ = n;
  }
  return {buf_.data() + end_, kCapacity - end_};
}

void FrameAssembler::commit(std::size_t n) {
  assert(end_ + n <= kCapacity);
  end_ += n;
}

std::size_t FrameAssembler::feed(std::span<const std::byte> data) {
  const std::span<std::byte> space = prepare();
  const std::size_t n = std::min(space.size(), data.size());
  std::memcpy(space.data(), data.data(), n);
  commit(n);
  return n;
}

bool FrameAssembler::next(RequestInputs& inputs) {
  if (buffered() < kRequestBytes) return false;
  inputs = decode_request(buf_.data() + begin_);
  begin_ += kRequestBytes;
  if (begin_ == end_) begin_ = end_ = 0;
  return true;
}

const std::byte* FrameAssembler::next_frame() {
  if (buffered() < frame_bytes_) return nullptr;
  const std::byte* f = buf_.data() + begin_;
  begin_ += frame_bytes_;
  // Not reset to 0 when empty: the caller still reads the frame; prepare() compacts.
  return f;
}

void FrameAssembler::pop(std::size_t n) {
  assert(n <= buffered());
  begin_ += n;
  if (begin_ == end_) begin_ = end_ = 0;
}

void FrameAssembler::set_frame_bytes(std::size_t n) {
  assert(n >= 1 && n <= kCapacity);
  frame_bytes_ = n;
}

int InputSanitizer::apply(RequestInputs& inputs) {
  int changed = 0;
  ++counts_.frames;
  for (std::size_t i = 0; i < kRequestFloats; ++i) {
    float& v = inputs[i];
    if (!std::isfinite(v)) {
      v = last_valid_[i];
      ++counts_.replaced;
      ++changed;
      continue;
    }
    if (v < 0.0f || v > 1.0f) {
      v = std::clamp(v, 0.0f, 1.0f);
      ++counts_.clamped;
      ++changed;
    }
    last_valid_[i] = v;
  }
  return changed;
}

}  // namespace handretarget
