// Strict reading of JSON objects (configs, model-file headers): every key read is typed and
// checked, and finish() rejects keys nobody read, so a typo is an error naming the key path.
// Integers are never truncated: 2.5 or 3e9 for an int is an error, not 2 or INT_MIN.
#pragma once

#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"

namespace handretarget {

// An interval of accepted numbers. str() is how messages print it: "[0, 1)", "(0, 10]".
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static constexpr Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static constexpr Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
  static constexpr Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  bool contains(double v) const;  // false for NaN
  std::string str() const;
};

// The name each value of an enum has in configs and files, e.g. {SplitMode::kTime, "time"}.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};
template <typename E, std::size_t N>
constexpr const char* enum_name(E value, const EnumName<E> (&names)[N]) {
  for (const auto& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

// v as messages print it: integers without a fraction ("1000000"), others shortest ("2.5e-05").
std::string format_number(double v);
// A float32 value as messages print it: the shortest text that reads back as the same float
// ("-0.25", "1e-05"), "nan", "inf".
std::string format_float(float v);

// A JSON value as an error message shows it: its compact dump in ASCII (other characters as
// \uXXXX, invalid UTF-8 replaced), cut after max_chars with the full size after it:
// [1,2,3,4,...] (10000000 bytes). Every message that echoes a value read from a file goes
// through this or quote_excerpt (core/quote.h), so a message stays one short line.
std::string json_excerpt(const nlohmann::json& v, std::size_t max_chars = 60);

// Where byte offset `at` of text is, as messages print it: "line 3, column 14 (byte 41)";
// lines and columns count from 1, columns in bytes.
std::string text_position(std::string_view text, std::size_t at);

// The first object key, at any depth, that repeats an earlier key of the same object (keys
// compared after their escapes are decoded, so "a" and "\u0061" are one key), as
// "duplicate key 'loss' at line 3, column 5 (byte 40); the first is at line 2, column 5
// (byte 22)"; "" when there is none. text must be valid JSON (parse it first): this checks
// keys, not syntax. nlohmann::json keeps the last of two equal keys silently, so every JSON
// this project reads (configs, suites, model headers) goes through it.
std::string duplicate_key_problem(std::string_view text);

// text parsed as one JSON value, for name's messages. ConfigError "<name>: not valid JSON at
// line L, column C (byte B)", "<name>: not usable JSON: ..." (a number beyond double's range) or
// "<name>: duplicate key ..." (above).
nlohmann::json parse_json(std::string_view text, const std::string& name);

class JsonReader {
 public:
  // path names the object in messages, e.g. "fcnn.json: model".
  // The reader keeps a reference to object: it must outlive the reader (a temporary is refused).
  JsonReader(const nlohmann::json& object, std::string path);
  JsonReader(nlohmann::json&&, std::string) = delete;

  bool has(const std::string& key) const;
  // The value at key converted to T, or fallback if the key is absent. ConfigError
  // "<path>.<key>: expected <type>, got <json>" if present with the wrong type, or (integers)
  // outside T's range or not integral, or (float) beyond float's range.
  template <typename T>
  T get(const std::string& key, const T& fallback) {
    if (!has(key)) {
      used_.insert(key);
      return fallback;
    }
    return require<T>(key);
  }
  template <typename T>
  T require(const std::string& key) {
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      return require_int<T>(key, std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
    } else if constexpr (std::is_floating_point_v<T>) {
      // A float must stay finite once converted; a double takes any JSON number.
      constexpr double kMax = sizeof(T) < sizeof(double) ? double(std::numeric_limits<T>::max())
                                                         : std::numeric_limits<double>::infinity();
      return static_cast<T>(require_number(key, Range::closed(-kMax, kMax)));
    } else {
      const nlohmann::json& v = value_of(key);
      try {
        return v.get<T>();
      } catch (const nlohmann::json::exception&) {
        throw ConfigError(path_ + "." + key + ": expected " + type_name<T>() + ", got " + json_excerpt(v));
      }
    }
  }

  // An integer in [lo, hi] (a JSON integer, or a number with an integral value such as 1e3).
  // ConfigError "<path>.<key>: expected an integer in lo..hi, got <json>" otherwise.
  template <typename T>
  T get_int(const std::string& key, T fallback, T lo, T hi) {
    if (!has(key)) {
      used_.insert(key);
      return fallback;
    }
    return require_int<T>(key, lo, hi);
  }
  template <typename T>
  T require_int(const std::string& key, T lo, T hi) {
    const nlohmann::json& v = value_of(key);
    if constexpr (std::is_signed_v<T>) {
      std::int64_t x = 0;
      if (!to_int64(v, lo, hi, x)) fail_int(key, std::to_string(lo), std::to_string(hi), v);
      return static_cast<T>(x);
    } else {
      std::uint64_t x = 0;
      if (!to_uint64(v, lo, hi, x)) fail_int(key, std::to_string(lo), std::to_string(hi), v);
      return static_cast<T>(x);
    }
  }
  // A list of integers, each in [lo, hi], with min_size..max_size entries.
  template <typename T>
  std::vector<T> get_int_list(const std::string& key, const std::vector<T>& fallback, T lo, T hi,
                              std::size_t min_size, std::size_t max_size) {
    if (!has(key)) {
      used_.insert(key);
      return fallback;
    }
    return require_int_list<T>(key, lo, hi, min_size, max_size);
  }
  template <typename T>
  std::vector<T> require_int_list(const std::string& key, T lo, T hi, std::size_t min_size, std::size_t max_size) {
    const nlohmann::json& v = value_of(key);
    const auto fail = [&] { fail_list(key, std::to_string(lo), std::to_string(hi), min_size, max_size, v); };
    if (!v.is_array() || v.size() < min_size || v.size() > max_size) fail();
    std::vector<T> out;
    for (const auto& e : v) {
      if constexpr (std::is_signed_v<T>) {
        std::int64_t x = 0;
        if (!to_int64(e, lo, hi, x)) fail();
        out.push_back(static_cast<T>(x));
      } else {
        std::uint64_t x = 0;
        if (!to_uint64(e, lo, hi, x)) fail();
        out.push_back(static_cast<T>(x));
      }
    }
    return out;
  }
  // A number in range; ConfigError "<path>.<key>: expected a number in [0, 1), got <json>".
  double get_number(const std::string& key, double fallback, const Range& range);
  double require_number(const std::string& key, const Range& range);

  // A sub-object reader ("<path>.<key>"); an absent key gives an empty object.
  JsonReader child(const std::string& key);
  const nlohmann::json& raw(const std::string& key);
  // One of the allowed strings; ConfigError listing them otherwise.
  std::string get_choice(const std::string& key, const std::string& fallback,
                         const std::vector<std::string>& allowed);
  // One of the names in the table, as its enum value; ConfigError listing them otherwise.
  template <typename E, std::size_t N>
  E get_enum(const std::string& key, E fallback, const EnumName<E> (&names)[N]) {
    std::vector<std::string> allowed;
    for (const auto& n : names) allowed.emplace_back(n.name);
    const std::string v = get_choice(key, enum_name(fallback, names), allowed);
    for (const auto& n : names) {
      if (v == n.name) return n.value;
    }
    return fallback;  // unreachable: get_choice accepted only the table's names
  }
  // Throws ConfigError naming every key that was never read.
  void finish() const;
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  template <typename T>
  static std::string type_name();
  // The value at key (marked as read); ConfigError if it is missing.
  const nlohmann::json& value_of(const std::string& key);
  static bool to_int64(const nlohmann::json& v, std::int64_t lo, std::int64_t hi, std::int64_t& out);
  static bool to_uint64(const nlohmann::json& v, std::uint64_t lo, std::uint64_t hi, std::uint64_t& out);
  [[noreturn]] void fail_int(const std::string& key, const std::string& lo, const std::string& hi,
                             const nlohmann::json& got) const;
  [[noreturn]] void fail_list(const std::string& key, const std::string& lo, const std::string& hi,
                              std::size_t min_size, std::size_t max_size, const nlohmann::json& got) const;
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> used_;
};

template <typename T>
std::string JsonReader::type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "a boolean";
  } else if constexpr (std::is_integral_v<T>) {
    return "an integer";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a number";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "a string";
  } else {
    return "a value of another type";
  }
}

}  // namespace handretarget
