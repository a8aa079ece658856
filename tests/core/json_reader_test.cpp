// JsonReader: integers are never truncated, numbers are checked against their range, and a
// message shows at most a short excerpt of a bad value.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"

using namespace handretarget;
using Json = nlohmann::json;

namespace {
// Parses text as the value of key "k" (so number formats are JSON's, not C++'s).
Json object_with(const std::string& value_text) { return Json::parse("{\"k\": " + value_text + "}"); }
}  // namespace

TEST_CASE("JsonReader integers: non-integers and values beyond the type are errors", "[core][json]") {
  SECTION("2.5 is not an int (nlohmann alone truncates it to 2)") {
    const Json j = object_with("2.5");
    JsonReader r(j, "c");
    CHECK_THROWS_WITH(r.get<int>("k", 0), Catch::Contains("c.k: expected an integer") && Catch::Contains("2.5"));
  }
  SECTION("3e9 is integral but beyond int (nlohmann alone gives INT_MIN or worse)") {
    const Json j = object_with("3e9");
    JsonReader r(j, "c");
    CHECK_THROWS_WITH(r.get<int>("k", 0), Catch::Contains("-2147483648..2147483647"));
  }
  SECTION("4294967297 does not wrap to 1") {
    const Json j = object_with("4294967297");
    JsonReader r(j, "c");
    CHECK_THROWS_AS(r.get<int>("k", 0), ConfigError);
  }
  SECTION("-1 is not an unsigned seed (nlohmann alone gives 2^64 - 1)") {
    const Json j = object_with("-1");
    JsonReader r(j, "c");
    CHECK_THROWS_WITH(r.get<std::uint64_t>("k", 0), Catch::Contains("0..18446744073709551615"));
  }
  SECTION("integral numbers in any JSON spelling are accepted") {
    for (const char* text : {"1000", "1e3", "1000.0", "1E+3"}) {
      const Json j = object_with(text);
      JsonReader r(j, "c");
      CHECK(r.get_int("k", 0, 1, 1000) == 1000);
    }
    // A non-negative int built in C++ is stored signed; it is still a valid unsigned.
    const Json built = {{"k", 3}};
    JsonReader b(built, "c");
    CHECK(b.get<std::uint64_t>("k", 0) == 3);
    const Json big = object_with("18446744073709551615");
    JsonReader r(big, "c");
    CHECK(r.get<std::uint64_t>("k", 0) == 18446744073709551615ull);
  }
  SECTION("get_int names the range; the fallback applies only when the key is absent") {
    const Json j = object_with("0");
    JsonReader r(j, "c");
    CHECK_THROWS_WITH(r.get_int("k", 5, 1, 9), Catch::Equals("c.k: expected an integer in 1..9, got 0"));
    const Json empty = Json::object();
    JsonReader e(empty, "c");
    CHECK(e.get_int("k", 5, 1, 9) == 5);
  }
  SECTION("a string is refused with the type") {
    const Json j = object_with("\"many\"");
    JsonReader r(j, "c");
    CHECK_THROWS_WITH(r.get_int("k", 1, 1, 9), Catch::Contains("integer") && Catch::Contains("\"many\""));
  }
}

TEST_CASE("JsonReader integer lists: every entry and the length are checked", "[core][json]") {
  const Json j = Json::parse(R"({"a": [4, 8], "b": [4, 2.5], "c": [], "d": [100000000], "e": 3})");
  JsonReader r(j, "m");
  CHECK(r.get_int_list<long>("a", {}, 1, 16, 1, 4) == std::vector<long>{4, 8});
  CHECK_THROWS_WITH(r.get_int_list<long>("b", {}, 1, 16, 1, 4), Catch::Contains("m.b") && Catch::Contains("[4,2.5]"));
  CHECK_THROWS_WITH(r.get_int_list<long>("c", {}, 1, 16, 1, 4), Catch::Contains("1 to 4 integers"));
  CHECK_THROWS_WITH(r.get_int_list<long>("d", {}, 1, 16, 1, 4), Catch::Contains("each in 1..16"));
  CHECK_THROWS_AS(r.get_int_list<long>("e", {}, 1, 16, 1, 4), ConfigError);
  CHECK(r.get_int_list<long>("absent", {7}, 1, 16, 1, 4) == std::vector<long>{7});
}

TEST_CASE("JsonReader numbers: ranges with open and closed ends, float overflow", "[core][json]") {
  const Json j = Json::parse(R"({"one": 1, "neg": -1e-9, "half": 0.5, "huge": 1e39, "s": "x"})");
  JsonReader r(j, "t");
  CHECK(r.get_number("half", 0, Range::open(0, 1)) == 0.5);
  CHECK_THROWS_WITH(r.get_number("one", 0, Range::closed_open(0, 1)),
                    Catch::Equals("t.one: expected a number in [0, 1), got 1"));
  CHECK(r.get_number("one", 0, Range::open_closed(0, 1)) == 1.0);
  CHECK_THROWS_WITH(r.get_number("neg", 0, Range::closed(0, 1000)), Catch::Contains("[0, 1000]"));
  // 1e39 is a fine double but infinite as a float.
  CHECK(r.get<double>("huge", 0) == 1e39);
  CHECK_THROWS_WITH(r.get<float>("huge", 0), Catch::Contains("t.huge") && Catch::Contains("3.4028234663852886e+38"));
  CHECK_THROWS_WITH(r.get<double>("s", 0), Catch::Equals("t.s: expected a number, got \"x\""));
  CHECK(Range::open_closed(0, 100).str() == "(0, 100]");
  CHECK(Range::closed_open(-2.5, 1e-8).str() == "[-2.5, 1e-08)");
  CHECK_FALSE(Range::closed(0, 1).contains(std::nan("")));
}

TEST_CASE("JsonReader messages quote at most 80 characters of a bad value", "[core][json]") {
  Json j;
  j["k"] = std::string(10'000'000, 'x');
  JsonReader r(j, "c");
  try {
    r.get<int>("k", 0);
    FAIL("no error");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    CHECK(what.size() < 200);
    CHECK_THAT(what, Catch::Contains("(10000002 bytes)"));
  }
  JsonReader c(j, "c");
  try {
    c.get_choice("k", "a", {"a", "b"});
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).size() < 200);
  }
}

TEST_CASE("duplicate_key_problem: a key repeated in one object, at any depth, with both places", "[core][json]") {
  CHECK(duplicate_key_problem(R"({"a": 1, "b": {"a": 2}, "c": [{"a": 3}, {"a": 4}]})") == "");
  CHECK(duplicate_key_problem(R"([1, "a", "a", {"x": "a", "y": "a"}])") == "");
  CHECK(duplicate_key_problem(R"({"a": 1, "a": 2})") ==
        "duplicate key 'a' at line 1, column 10 (byte 9); the first is at line 1, column 2 (byte 1)");
  // Nested in an array of objects, after strings holding quotes, braces and commas.
  const std::string nested = "{\"list\": [{\"s\": \"x\\\",{\\\"s\\\": 1}\",\n  \"t\": 1, \"s\": 2}]}";
  CHECK_THAT(duplicate_key_problem(nested), Catch::Contains("duplicate key 's' at line 2, column 11"));
  // Keys compare after decoding: \u0061 is "a", a surrogate pair is one character.
  CHECK_THAT(duplicate_key_problem(R"({"a": 1, "\u0061": 2})"), Catch::Contains("duplicate key 'a'"));
  CHECK_THAT(duplicate_key_problem("{\"\xf0\x9f\x98\x80\": 1, \"\\ud83d\\ude00\": 2}"), Catch::Contains("duplicate key"));
  CHECK(duplicate_key_problem(R"({"a": 1, "\u0062": 2})") == "");
  // Deep nesting costs no stack.
  const std::string deep = std::string(100000, '[') + R"({"k": 1, "k": 2})" + std::string(100000, ']');
  CHECK_THAT(duplicate_key_problem(deep), Catch::Contains("duplicate key 'k'"));
}

TEST_CASE("parse_json: syntax errors and duplicate keys name the line and column", "[core][json]") {
  CHECK(parse_json(R"({"a": [1, 2]})", "c.json")["a"][1] == 2);
  CHECK_THROWS_WITH(parse_json("{\"a\": 1,\n \"b\": }", "c.json"),
                    Catch::StartsWith("c.json: not valid JSON at line 2, column"));
  CHECK_THROWS_WITH(parse_json("{\"loss\": \"bogus\", \"loss\": \"mse\"}", "c.json"),
                    Catch::StartsWith("c.json: duplicate key 'loss' at line 1, column 19 (byte 18)"));
  CHECK_THROWS_AS(parse_json("[1e999]", "c.json"), ConfigError);
}

TEST_CASE("json_excerpt: a value cut to a short ASCII line with its size", "[core][json]") {
  CHECK(json_excerpt(Json::array({1, 2})) == "[1,2]");
  const std::string big = json_excerpt(Json(std::string(1'000'000, 'x')));
  CHECK(big.size() < 100);
  CHECK_THAT(big, Catch::EndsWith("... (1000002 bytes)"));
  // Invalid UTF-8 and non-ASCII never reach a terminal raw, and never throw.
  CHECK(json_excerpt(Json(std::string("\xff\xfe"))) == "\"\\ufffd\\ufffd\"");
  CHECK(json_excerpt(Json(std::string("\xc3\xa9"))) == "\"\\u00e9\"");
}

TEST_CASE("JsonReader::finish names a few unknown keys and counts the rest", "[core][json]") {
  Json j = Json::object();
  for (int i = 0; i < 100000; ++i) {
    std::string key = "k";  // not "k" + to_string(i): GCC 12 at -O3 warns -Wrestrict inside it
    key += std::to_string(i);
    j[key] = i;
  }
  JsonReader r(j, "c");
  try {
    r.finish();
    FAIL("no error");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    CHECK(what.size() < 200);
    CHECK_THAT(what, Catch::Contains("and 99995 more"));
  }
}
