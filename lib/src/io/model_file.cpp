#include "handretarget/io/model_file.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/core/json_reader.h"

namespace handretarget {

static_assert(std::endian::native == std::endian::little,
              "the model file stores little-endian floats; add byte swapping for this platform");

namespace {

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

void put_u32(std::string& s, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  s.append(b, 4);
}
void put_u64(std::string& s, std::uint64_t v) {
  char b[8];
  std::memcpy(b, &v, 8);
  s.append(b, 8);
}
template <typename T>
T get_le(std::string_view bytes, std::size_t at) {
  T v;
  std::memcpy(&v, bytes.data() + at, sizeof(T));
  return v;
}

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw ParseError(name + ": " + what);
}

std::string hex32(std::uint32_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 28; shift >= 0; shift -= 4) s.push_back(digits[(v >> shift) & 0xFu]);
  return s;
}

// Model headers nest a few levels (training.config.split...); nlohmann::json copies and dumps
// a value by recursion, one stack frame per level, so a header of 200,000 nested arrays
// overflowed the stack when the loader kept a copy of it.
constexpr int kMaxHeaderDepth = 64;

// The byte offset where JSON text first nests deeper than kMaxHeaderDepth, or npos. Brackets
// inside strings do not count; invalid JSON is the parser's to report.
std::size_t too_deep_at(std::string_view text) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxHeaderDepth) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return std::string_view::npos;
}

constexpr std::size_t kFileCrcAt = 12;
constexpr std::size_t kFileCrcFrom = 16;  // the checksum covers bytes 16..end

}  // namespace

std::uint32_t crc32(std::string_view bytes) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char ch : bytes) c = table[(c ^ ch) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string serialize_model_file(nlohmann::json header, const std::vector<NamedMatrix>& tensors) {
  std::string data;
  nlohmann::json list = nlohmann::json::array();
  for (const NamedMatrix& t : tensors) {
    list.push_back({{"name", t.name}, {"shape", {t.value.rows(), t.value.cols()}}, {"offset", data.size()}});
    data.append(reinterpret_cast<const char*>(t.value.data()),
                static_cast<std::size_t>(t.value.size()) * sizeof(float));
  }
  header["tensors"] = list;
  header["data_bytes"] = data.size();
  header["data_crc32"] = crc32(data);
  const std::string h = header.dump(1);
  std::string out(kModelMagic, sizeof(kModelMagic));
  put_u32(out, kModelFormatVersion);
  put_u32(out, 0);  // the file checksum, filled in below
  put_u64(out, h.size());
  out += h;
  out += data;
  const std::uint32_t file_crc = crc32(std::string_view(out).substr(kFileCrcFrom));
  std::memcpy(&out[kFileCrcAt], &file_crc, sizeof file_crc);
  return out;
}

ParsedModelFile parse_model_file(std::string_view bytes, const std::string& name) {
  constexpr std::size_t kPrefix = 24;
  if (bytes.size() < kPrefix) {
    fail(name, "file is " + std::to_string(bytes.size()) +
                   " bytes, shorter than the 24-byte model-file prefix (truncated or not a model file)");
  }
  if (std::memcmp(bytes.data(), kModelMagic, sizeof(kModelMagic)) != 0) {
    fail(name, "bytes 0-7: wrong magic, expected \"HRTMODEL\" (not a handretarget model file)");
  }
  const auto version = get_le<std::uint32_t>(bytes, 8);
  if (version < kOldestModelFormatVersion || version > kModelFormatVersion) {
    fail(name, "byte 8: format version " + std::to_string(version) + ", this build reads versions " +
                   std::to_string(kOldestModelFormatVersion) + " to " + std::to_string(kModelFormatVersion) +
                   (version > kModelFormatVersion ? " (written by a newer handretarget?)" : " (not a model file?)"));
  }
  const auto stored_crc = get_le<std::uint32_t>(bytes, kFileCrcAt);
  if (version == 1 && stored_crc != 0) {
    fail(name, "bytes 12-15: reserved field is " + std::to_string(stored_crc) +
                   " in a version-1 file, where it must be 0 (a corrupt file)");
  }
  const auto header_len = get_le<std::uint64_t>(bytes, 16);
  if (header_len > kMaxHeaderBytes) {
    fail(name, "byte 16: header length " + std::to_string(header_len) + " exceeds the cap of " +
                   std::to_string(kMaxHeaderBytes) + " bytes");
  }
  if (header_len > bytes.size() - kPrefix) {
    fail(name, "byte 16: header length " + std::to_string(header_len) + " runs past the end of the " +
                   std::to_string(bytes.size()) + "-byte file (truncated)");
  }
  ParsedModelFile out;
  out.format_version = version;
  out.header_protected = version >= 2;
  if (version >= 2) {
    // Before anything reads the header: from here on every byte is known to be as written.
    const std::uint32_t computed = crc32(bytes.substr(kFileCrcFrom));
    if (computed != stored_crc) {
      fail(name, "checksum mismatch: the file is corrupt (stored crc32 " + hex32(stored_crc) + ", computed " +
                     hex32(computed) + ")");
    }
  }
  if (const std::size_t at = too_deep_at(bytes.substr(kPrefix, header_len)); at != std::string_view::npos) {
    fail(name, "header is nested deeper than " + std::to_string(kMaxHeaderDepth) + " levels (at header byte " +
                   std::to_string(at) + "); a model header needs a few");
  }
  try {
    out.header = nlohmann::json::parse(bytes.substr(kPrefix, header_len));
  } catch (const nlohmann::json::parse_error& e) {
    fail(name, "header is not valid JSON (at header byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406, a number too large for a double (found by tests/fuzz).
    fail(name, std::string("header is not usable JSON: ") + e.what());
  }
  if (const std::string dup = duplicate_key_problem(bytes.substr(kPrefix, header_len)); !dup.empty()) {
    fail(name, "header: " + dup + ", counted from the header's first byte");
  }
  if (!out.header.is_object()) fail(name, "header: expected a JSON object");
  const std::string_view data = bytes.substr(kPrefix + header_len);
  auto field = [&](const char* key) -> const nlohmann::json& {
    if (!out.header.contains(key)) fail(name, std::string("header: missing field '") + key + "'");
    return out.header.at(key);
  };
  const nlohmann::json& data_bytes = field("data_bytes");
  if (!data_bytes.is_number_unsigned() || data_bytes.get<std::uint64_t>() != data.size()) {
    fail(name, "header.data_bytes is " + json_excerpt(data_bytes) + " but the data section has " +
                   std::to_string(data.size()) + " bytes (truncated or padded file)");
  }
  const nlohmann::json& crc = field("data_crc32");
  if (!crc.is_number_unsigned() || crc.get<std::uint64_t>() != crc32(data)) {
    fail(name, "data checksum mismatch (header.data_crc32 " + json_excerpt(crc) + ", data has " +
                   std::to_string(crc32(data)) + "): the file is corrupt");
  }
  const nlohmann::json& list = field("tensors");
  if (!list.is_array()) fail(name, "header.tensors: expected an array");
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& t = list[i];
    const std::string where = "header.tensors[" + std::to_string(i) + "]";
    if (!t.is_object() || !t.contains("name") || !t["name"].is_string() || !t.contains("shape") ||
        !t["shape"].is_array() || t["shape"].size() != 2 || !t["shape"][0].is_number_unsigned() ||
        !t["shape"][1].is_number_unsigned() || !t.contains("offset") ||
        !t["offset"].is_number_unsigned()) {
      fail(name, where + ": expected {name: string, shape: [rows, cols], offset: bytes}");
    }
    const auto r = t["shape"][0].get<std::uint64_t>();
    const auto c = t["shape"][1].get<std::uint64_t>();
    const auto off = t["offset"].get<std::uint64_t>();
    const std::uint64_t limit = data.size() / sizeof(float);
    if ((c != 0 && r > limit / c) || r * c > limit) {
      fail(name, where + " ('" + t["name"].get<std::string>() + "'): shape [" + std::to_string(r) +
                     "," + std::to_string(c) + "] does not fit in the data section");
    }
    const std::uint64_t len = r * c * sizeof(float);
    if (off > data.size() || len > data.size() - off) {
      fail(name, where + " ('" + t["name"].get<std::string>() + "'): bytes " + std::to_string(off) +
                     "+" + std::to_string(len) + " run past the data section of " +
                     std::to_string(data.size()) + " bytes");
    }
    ranges.emplace_back(off, off + len);
    NamedMatrix m{t["name"].get<std::string>(),
                  Matrix(static_cast<Index>(r), static_cast<Index>(c))};
    if (len > 0) std::memcpy(m.value.data(), data.data() + off, len);
    if (!m.value.allFinite()) fail(name, "tensor '" + m.name + "' holds NaN or Inf values");
    out.tensors.push_back(std::move(m));
  }
  std::sort(ranges.begin(), ranges.end());
  for (std::size_t i = 1; i < ranges.size(); ++i) {
    if (ranges[i].first < ranges[i - 1].second) fail(name, "header.tensors: data ranges overlap");
  }
  return out;
}

std::string read_model_file(const std::string& path) {
  FileReader reader(path);
  std::string bytes;
  constexpr std::size_t kPrefix = 24;
  if (reader.read(bytes, kPrefix) < kPrefix || std::memcmp(bytes.data(), kModelMagic, sizeof(kModelMagic)) != 0) {
    return bytes;
  }
  const auto header_len = get_le<std::uint64_t>(bytes, 16);
  if (header_len > kMaxHeaderBytes) return bytes;
  if (reader.read(bytes, header_len) < header_len) return bytes;
  // One byte past the limit tells that it is exceeded.
  if (reader.read(bytes, kMaxDataBytes + 1) > kMaxDataBytes) {
    throw ParseError(path + ": more than " + std::to_string(kMaxDataBytes) +
                     " bytes after the header, the limit for a model file's data section (2^28 float32 "
                     "parameters and their buffers); not a model file, or a corrupt one");
  }
  return bytes;
}

}  // namespace handretarget
