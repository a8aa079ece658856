// Strict reading of JSON objects (configs, model-file headers): every key read is typed and
// checked, and finish() rejects keys nobody read, so a typo is an error naming the key path.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"

namespace handretarget {

class JsonReader {
 public:
  // path names the object in messages, e.g. "fcnn.json: model".
  JsonReader(const nlohmann::json& object, std::string path);

  bool has(const std::string& key) const;
  // The value at key converted to T, or fallback if the key is absent. ConfigError
  // "<path>.<key>: expected <type>, got <json>" if present with the wrong type.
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
    used_.insert(key);
    if (!has(key)) throw ConfigError(path_ + ": missing required key '" + key + "'");
    try {
      return object_.at(key).get<T>();
    } catch (const nlohmann::json::exception&) {
      throw ConfigError(path_ + "." + key + ": expected " + type_name<T>() + ", got " +
                        object_.at(key).dump());
    }
  }
  // A sub-object reader ("<path>.<key>"); an absent key gives an empty object.
  JsonReader child(const std::string& key);
  const nlohmann::json& raw(const std::string& key);
  // One of the allowed strings; ConfigError listing them otherwise.
  std::string get_choice(const std::string& key, const std::string& fallback,
                         const std::vector<std::string>& allowed);
  // Throws ConfigError naming every key that was never read.
  void finish() const;
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  template <typename T>
  static std::string type_name();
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
