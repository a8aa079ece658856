#include "handretarget/core/json_reader.h"

#include "handretarget/core/quote.h"
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>

namespace handretarget {

namespace {
const nlohmann::json& empty_object() {
  static const nlohmann::json e = nlohmann::json::object();
  return e;
}

std::string brief(const nlohmann::json& v) { return json_excerpt(v, 80); }

// 2^63 and 2^64 as doubles: the first integral doubles outside int64 and uint64.
constexpr double kTwo63 = 9223372036854775808.0;
constexpr double kTwo64 = 18446744073709551616.0;

bool integral(double d) { return std::isfinite(d) && d == std::trunc(d); }
}  // namespace

std::string json_excerpt(const nlohmann::json& v, std::size_t max_chars) {
  std::string s = v.dump(-1, ' ', /*ensure_ascii=*/true, nlohmann::json::error_handler_t::replace);
  if (s.size() <= max_chars) return s;
  const std::size_t full = s.size();
  s.resize(max_chars);
  return s + "... (" + std::to_string(full) + " bytes)";
}

std::string text_position(std::string_view text, std::size_t at) {
  if (at > text.size()) at = text.size();
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(at - line_start + 1) + " (byte " +
         std::to_string(at) + ")";
}

namespace {
void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xc0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xe0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    out += static_cast<char>(0xf0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  }
}

std::uint32_t hex4(std::string_view text, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < 4 && at + k < text.size(); ++k) {
    const char c = text[at + k];
    v = v * 16 + static_cast<std::uint32_t>(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  }
  return v;
}

// The string starting at text[i] == '"', decoded (escapes to UTF-8); i ends after its closing quote.
std::string decode_string(std::string_view text, std::size_t& i) {
  std::string out;
  ++i;
  while (i < text.size() && text[i] != '"') {
    if (text[i] != '\\' || i + 1 >= text.size()) {
      out += text[i++];
      continue;
    }
    const char e = text[i + 1];
    i += 2;
    switch (e) {
      case 'b': out += '\b'; break;
      case 'f': out += '\f'; break;
      case 'n': out += '\n'; break;
      case 'r': out += '\r'; break;
      case 't': out += '\t'; break;
      case 'u': {
        std::uint32_t cp = hex4(text, i);
        i += 4;
        if (cp >= 0xd800 && cp < 0xdc00 && i + 6 <= text.size() && text[i] == '\\' && text[i + 1] == 'u') {
          const std::uint32_t low = hex4(text, i + 2);
          if (low >= 0xdc00 && low < 0xe000) {
            cp = 0x10000 + ((cp - 0xd800) << 10) + (low - 0xdc00);
            i += 6;
          }
        }
        append_utf8(out, cp);
        break;
      }
      default: out += e;  // '"', '\\', '/'
    }
  }
  ++i;
  return out;
}
}  // namespace

std::string duplicate_key_problem(std::string_view text) {
  struct Frame {
    bool object = false;
    bool expect_key = false;
    std::map<std::string, std::size_t> keys;  // key -> its byte offset
  };
  std::vector<Frame> open;  // iterative: the nesting depth costs no stack
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '"') {
      const std::size_t at = i;
      std::string s = decode_string(text, i);
      if (!open.empty() && open.back().object && open.back().expect_key) {
        Frame& f = open.back();
        f.expect_key = false;
        const auto [it, fresh] = f.keys.emplace(std::move(s), at);
        if (!fresh) {
          return "duplicate key " + quote_excerpt(it->first) + " at " + text_position(text, at) + "; the first is at " +
                 text_position(text, it->second);
        }
      }
      continue;
    }
    if (c == '{' || c == '[') {
      open.push_back({c == '{', c == '{', {}});
    } else if ((c == '}' || c == ']') && !open.empty()) {
      open.pop_back();
    } else if (c == ',' && !open.empty() && open.back().object) {
      open.back().expect_key = true;
    }
    ++i;
  }
  return "";
}

nlohmann::json parse_json(std::string_view text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts from 1 and points at the byte the parser stopped on.
    throw ConfigError(name + ": not valid JSON at " + text_position(text, e.byte == 0 ? 0 : e.byte - 1));
  } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
    throw ConfigError(name + ": not usable JSON: " + e.what());
  }
  if (const std::string dup = duplicate_key_problem(text); !dup.empty()) {
    throw ConfigError(name + ": " + dup + " (a JSON object names each key once)");
  }
  return j;
}

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

std::string format_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (integral(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string format_float(float v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Range::str() const {
  return std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + (hi_open ? ")" : "]");
}

JsonReader::JsonReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw ConfigError(path_ + ": expected a JSON object, got " +
                      quote_excerpt(object_.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace), '`'));
  }
}

bool JsonReader::has(const std::string& key) const { return object_.contains(key); }

const nlohmann::json& JsonReader::value_of(const std::string& key) {
  used_.insert(key);
  if (!has(key)) throw ConfigError(path_ + ": missing required key '" + key + "'");
  return object_.at(key);
}

bool JsonReader::to_int64(const nlohmann::json& v, std::int64_t lo, std::int64_t hi, std::int64_t& out) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) return false;
    out = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    out = v.get<std::int64_t>();
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!integral(d) || d < -kTwo63 || d >= kTwo63) return false;
    out = static_cast<std::int64_t>(d);
  } else {
    return false;
  }
  return out >= lo && out <= hi;
}

bool JsonReader::to_uint64(const nlohmann::json& v, std::uint64_t lo, std::uint64_t hi, std::uint64_t& out) {
  if (v.is_number_unsigned()) {
    out = v.get<std::uint64_t>();
  } else if (v.is_number_integer()) {  // signed storage: parsed negatives, or ints built in C++
    const auto s = v.get<std::int64_t>();
    if (s < 0) return false;
    out = static_cast<std::uint64_t>(s);
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!integral(d) || d < 0.0 || d >= kTwo64) return false;
    out = static_cast<std::uint64_t>(d);
  } else {
    return false;
  }
  return out >= lo && out <= hi;
}

void JsonReader::fail_int(const std::string& key, const std::string& lo, const std::string& hi,
                          const nlohmann::json& got) const {
  throw ConfigError(path_ + "." + key + ": expected an integer in " + lo + ".." + hi + ", got " + brief(got));
}

void JsonReader::fail_list(const std::string& key, const std::string& lo, const std::string& hi,
                           std::size_t min_size, std::size_t max_size, const nlohmann::json& got) const {
  throw ConfigError(path_ + "." + key + ": expected a list of " + std::to_string(min_size) + " to " +
                    std::to_string(max_size) + " integers, each in " + lo + ".." + hi + ", got " + brief(got));
}

double JsonReader::require_number(const std::string& key, const Range& range) {
  const nlohmann::json& v = value_of(key);
  if (!v.is_number() || !range.contains(v.get<double>())) {
    const bool any = std::isinf(range.lo) && std::isinf(range.hi);
    throw ConfigError(path_ + "." + key + ": expected a number" + (any ? "" : " in " + range.str()) + ", got " +
                      brief(v));
  }
  return v.get<double>();
}

double JsonReader::get_number(const std::string& key, double fallback, const Range& range) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return require_number(key, range);
}

JsonReader JsonReader::child(const std::string& key) {
  used_.insert(key);
  if (!has(key)) return JsonReader(empty_object(), path_ + "." + key);
  return JsonReader(object_.at(key), path_ + "." + key);
}

const nlohmann::json& JsonReader::raw(const std::string& key) { return value_of(key); }

std::string JsonReader::get_choice(const std::string& key, const std::string& fallback,
                                   const std::vector<std::string>& allowed) {
  const std::string v = get<std::string>(key, fallback);
  for (const auto& a : allowed) {
    if (a == v) return v;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw ConfigError(path_ + "." + key + ": " + quote_excerpt(v) + " is not one of " + list);
}

void JsonReader::finish() const {
  // At most a few names, so a file of a million stray keys still gives a one-line message.
  constexpr std::size_t kShown = 5;
  std::string unknown;
  std::size_t count = 0;
  for (auto it = object_.begin(); it != object_.end(); ++it) {
    if (used_.count(it.key())) continue;
    if (++count <= kShown) unknown += (unknown.empty() ? "" : ", ") + quote_excerpt(it.key());
  }
  if (count > kShown) unknown += " and " + std::to_string(count - kShown) + " more";
  if (!unknown.empty()) {
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(path_ + ": unknown key " + unknown + " (known keys: " + known + ")");
  }
}

void JsonReader::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(path_ + "." + key + ": " + message);
}

}  // namespace handretarget
