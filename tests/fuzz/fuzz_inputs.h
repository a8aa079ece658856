// What the fuzz targets do with one input, shared with the regression test that replays every
// past finding and the seed corpus in the normal test suite (tests/fuzz/regression_test.cpp).
// Each function returns normally when the input was loaded (invariants hold) or refused with the
// library's documented exception; anything else throws FuzzFinding, crashes or trips a sanitizer.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/hello.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/trained_model.h"

namespace handretarget::fuzz {

class FuzzFinding : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

inline void require(bool ok, const char* what) {
  if (!ok) throw FuzzFinding(what);
}

inline void check_recording(const Recording& r) {
  require(r.rows() > 0, "a loaded recording has rows");
  require(r.inputs.cols() == kGloveInputs, "4 input columns");
  require(r.angles.rows() == r.rows() && r.angles.cols() == r.layout.n_angles(), "angles match the layout");
  require(r.lines.size() == static_cast<std::size_t>(r.rows()), "one line number per row");
  require(r.timestamps.empty() || r.timestamps.size() == static_cast<std::size_t>(r.rows()), "one time per row");
  for (Eigen::Index i = 0; i < r.inputs.size(); ++i) {
    require(r.inputs.data()[i] >= 0.0 && r.inputs.data()[i] <= 1.0, "inputs in [0, 1]");
  }
  for (Eigen::Index i = 0; i < r.angles.size(); ++i) {
    const double a = r.angles.data()[i];
    require(std::isfinite(a) && a > -180.0 && a <= 180.0, "angles finite, in (-180, 180]");
  }
  for (std::size_t i = 1; i < r.timestamps.size(); ++i) {
    require(r.timestamps[i] >= r.timestamps[i - 1], "time never goes backwards");
  }
}

// The CSV loaders: parse_recording (strict, then lenient options if strict refused) and
// parse_glove_inputs. Each parse_recording costs Debian fccp's 48 MiB buffer (RELIABILITY.md 5),
// hence the lenient pass only when it can differ.
inline void csv_input(std::string_view bytes) {
  const char* begin = bytes.data();
  const char* end = begin + bytes.size();
  try {
    check_recording(parse_recording("fuzz.csv", begin, end));
  } catch (const ParseError&) {
    CsvOptions lenient;
    lenient.skip_bad_rows = true;
    lenient.allow_missing_abduction = true;
    try {
      check_recording(parse_recording("fuzz.csv", begin, end, lenient));
    } catch (const ParseError&) {
    }
  }
  try {
    const GloveInputs g = parse_glove_inputs("fuzz.csv", begin, end);
    require(g.rows() > 0 && g.inputs.cols() == kGloveInputs && g.lines.size() == static_cast<std::size_t>(g.rows()),
            "glove inputs: rows, 4 columns, a line number per row");
  } catch (const ParseError&) {
  }
}

namespace detail {

inline void put_le(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

// "<JSON>\0<data>" -> a version-2 container with correct checksums, or "" if the JSON is no object.
inline std::string frame_model_file(std::string_view input) {
  const std::size_t nul = input.find('\0');
  if (nul == std::string_view::npos) return {};
  nlohmann::json header = nlohmann::json::parse(input.substr(0, nul), nullptr, /*allow_exceptions=*/false);
  if (!header.is_object()) return {};
  const std::string_view data = input.substr(nul + 1);
  header["data_bytes"] = data.size();
  header["data_crc32"] = crc32(data);
  const std::string text = header.dump();
  std::string out(kModelMagic, sizeof kModelMagic);
  put_le(out, kModelFormatVersion, 4);
  put_le(out, 0, 4);  // the file checksum, filled in below
  put_le(out, text.size(), 8);
  out += text;
  out += data;
  const std::uint32_t file_crc = crc32(std::string_view(out).substr(16));
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(12 + i)] = static_cast<char>((file_crc >> (8 * i)) & 0xffu);
  return out;
}

inline void load_model(std::string_view bytes) {
  TrainedModel m;
  try {
    m = parse_trained_model(bytes, "fuzz.hrm");
  } catch (const ParseError&) {
    return;
  } catch (const ConfigError&) {
    return;
  } catch (const ShapeError&) {
    return;
  }
  // A model the loader accepted is consistent: it serialises and loads again.
  try {
    parse_trained_model(serialize_trained_model(m), "fuzz-roundtrip.hrm");
  } catch (const std::exception& e) {
    throw FuzzFinding(std::string("an accepted model does not load again after saving: ") + e.what());
  }
}

}  // namespace detail

// The model-file loader (parse_trained_model, which runs parse_model_file first). Two forms, so
// mutations get past the data checksum to the header's meaning:
//  - bytes starting with the magic "HRTMODEL": a whole file, as is (version-2 seeds mostly meet
//    the file checksum; version-1 seeds reach the header's meaning);
//  - anything else: "<JSON header>\0<data section>", framed as version 2 with data_bytes,
//    data_crc32 and the file checksum filled in, so the layout, encoding, architecture and
//    tensor-shape checks are reached.
inline void model_input(std::string_view bytes) {
  if (bytes.size() >= sizeof kModelMagic && std::memcmp(bytes.data(), kModelMagic, sizeof kModelMagic) == 0) {
    detail::load_model(bytes);
  } else if (const std::string file = detail::frame_model_file(bytes); !file.empty()) {
    detail::load_model(file);
  }
}

// The v2 hello parser (serve/hello.h) on arbitrary bytes, as a connection's first bytes: it never
// throws; an accepted hello has valid filters and encodes back to its own 32 bytes (reserved
// bytes are zero); a refusal names its field; every prefix agrees with the whole (a prefix is
// never "not a hello" when the whole is one, never accepted). The same bytes also go to the
// server-hello decoder, which returns or throws ParseError.
inline void hello_input(std::span<const std::byte> bytes) {
  const HelloParse whole = parse_hello(bytes);
  require(whole.state != HelloState::kNeedMore || bytes.size() < kHelloBytes, "32 bytes always decide");
  if (whole.state == HelloState::kAccepted) {
    require(bytes.size() >= kHelloBytes, "accepted from 32 bytes");
    try {
      if (whole.options.smooth) validate(whole.options.filters().one_euro, "fuzz");
    } catch (const ConfigError&) {
      throw FuzzFinding("an accepted hello has smoothing options out of range");
    }
    const auto again = encode_hello(whole.options);
    require(std::memcmp(again.data(), bytes.data(), kHelloBytes) == 0, "an accepted hello encodes to its own bytes");
  }
  if (whole.state == HelloState::kRefused) {
    require(!whole.field.empty() && whole.reason.rfind(whole.field + ": ", 0) == 0, "a refusal names its field");
  }
  for (std::size_t n = 0; n < std::min(bytes.size(), kHelloBytes); ++n) {
    const HelloState part = parse_hello(bytes.first(n)).state;
    require(part != HelloState::kAccepted, "a prefix shorter than 32 bytes is never accepted");
    if (part == HelloState::kNotHello) require(whole.state == HelloState::kNotHello, "not a hello stays not a hello");
    if (part == HelloState::kRefused) require(whole.state == HelloState::kRefused, "a refusal stays a refusal");
  }
  try {
    const ServerHello h = decode_server_hello(bytes);
    require(h.text.size() <= kMaxServerTextBytes, "server text within its cap");
  } catch (const ParseError&) {
  }
}

}  // namespace handretarget::fuzz
