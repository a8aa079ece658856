// The model file container: a versioned binary format holding one JSON header and named
// float32 matrices. The file is treated as hostile input when read.
//
// Layout (all integers little-endian):
//   bytes 0..7    magic "HRTMODEL"
//   bytes 8..11   uint32 format version (kModelFormatVersion = 3; versions 1 and 2 are still read)
//   bytes 12..15  uint32 CRC-32 (IEEE, as zlib) of every byte from offset 16 to the end of the
//                 file; in version 1 a reserved 0, so a version-1 header is not checksummed
//   bytes 16..23  uint64 header length H (at most kMaxHeaderBytes)
//   bytes 24..24+H-1   UTF-8 JSON header; its "tensors" array lists {name, shape:[r,c], offset}
//                      with offsets in bytes from the start of the data section; "data_bytes"
//                      and "data_crc32" describe the data section
//   bytes 24+H..  data section: each tensor's r*c float32 values, row-major, little-endian
// docs/model-format.md describes the header's fields. Version 3 adds the plan section (header
// "plan" and tensors "plan.*", io/model_plan.h); the container is that of version 2.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/tensor.h"

namespace handretarget {

inline constexpr char kModelMagic[8] = {'H', 'R', 'T', 'M', 'O', 'D', 'E', 'L'};
// What the writer writes; the reader also reads versions 2 (no plan section) and 1 (no plan,
// unprotected header).
inline constexpr std::uint32_t kModelFormatVersion = 3;
inline constexpr std::uint32_t kOldestModelFormatVersion = 1;
inline constexpr std::uint64_t kMaxHeaderBytes = 100ull << 20;  // as safetensors' reader
// The largest data section a valid file can have: a network at make_model's limit of 2^28
// float32 parameters (1 GiB), with 64 MiB for its buffers, the scaler, PCA and autoencoder.
inline constexpr std::uint64_t kMaxDataBytes = (1ull << 30) + (64ull << 20);

struct NamedMatrix {
  std::string name;
  Matrix value;
};

// header must be an object; its "tensors", "data_bytes" and "data_crc32" keys are written here.
// Always writes format version kModelFormatVersion.
std::string serialize_model_file(nlohmann::json header, const std::vector<NamedMatrix>& tensors);

struct ParsedModelFile {
  nlohmann::json header;
  std::vector<NamedMatrix> tensors;  // in header order
  std::uint32_t format_version = kModelFormatVersion;
  // Whether the file checksum covers the header too (version 2 on); a version-1 file's header
  // can be corrupted without any check noticing.
  bool header_protected = true;
};
// Checks magic, version (1: reserved field 0; 2: the file checksum), header length against the
// size, JSON syntax, every tensor range (in bounds, no overlap, no overflow), the data checksum
// and that every value is finite.
// ParseError "<name>: ..." naming the field or byte offset otherwise.
ParsedModelFile parse_model_file(std::string_view bytes, const std::string& name);

std::uint32_t crc32(std::string_view bytes);

// The bytes of the model file at path, read in order and never past what the prefix allows:
// bytes that do not start with the magic, or declare a header over kMaxHeaderBytes, are not
// read further (parse_model_file then names the problem), and a file longer than its header
// plus kMaxDataBytes is refused ("<path>: more than ... bytes after the header, the limit for
// a model file's data section"). So /dev/zero or an endless pipe fails at once. IoError if the
// file cannot be read; pipes and devices are read like files.
std::string read_model_file(const std::string& path);

}  // namespace handretarget
