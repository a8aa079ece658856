// The input-only CSV reader used by `handretarget-predict csv`.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/serve/glove_inputs.h"

using namespace handretarget;

namespace {
GloveInputs parse(const std::string& text) { return parse_glove_inputs("g.csv", text.data(), text.data() + text.size()); }
}  // namespace

TEST_CASE("glove inputs: only the 4 input columns are needed, in any order", "[serve][csv]") {
  const GloveInputs g = parse("IndexClosure, ThumbAbduction,ThumbClosure,MiddleClosure\n0.1,0.2,0.3,0.4\n0.5,0.6,0.7,0.8\n\n");
  REQUIRE(g.rows() == 2);
  CHECK(g.inputs(0, 0) == 0.3);  // ThumbClosure
  CHECK(g.inputs(0, 1) == 0.1);  // IndexClosure
  CHECK(g.inputs(0, 2) == 0.4);  // MiddleClosure
  CHECK(g.inputs(0, 3) == 0.2);  // ThumbAbduction
  CHECK(g.timestamps.empty());
  CHECK(g.lines == std::vector<long>{2, 3});
}

TEST_CASE("glove inputs: TimeStamp is kept and angle columns are ignored", "[serve][csv]") {
  const GloveInputs g = parse(
      "TimeStamp, Joint1Tx,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\r\n"
      "0.05,12.5,0,1,0.5,0.25\r\n0.10,-3,1,0,0.5,nan\r\n");
  REQUIRE(g.rows() == 2);
  CHECK(g.timestamps == std::vector<double>{0.05, 0.10});
  CHECK(g.inputs(1, 0) == 1.0);
  CHECK(std::isnan(g.inputs(1, 3)));  // left for the input policy
}

TEST_CASE("glove inputs: errors name file, line and column", "[serve][csv]") {
  CHECK_THROWS_WITH(parse("ThumbClosure,IndexClosure,MiddleClosure\n0,0,0\n"),
                    Catch::Contains("g.csv:1") && Catch::Contains("ThumbAbduction"));
  CHECK_THROWS_WITH(parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,x,0\n"),
                    Catch::Contains("g.csv:2") && Catch::Contains("MiddleClosure"));
  CHECK_THROWS_WITH(parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,0\n"),
                    Catch::Contains("g.csv:2") && Catch::Contains("cells"));
  CHECK_THROWS_AS(parse(""), ParseError);
  CHECK_THROWS_AS(parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n"), ParseError);
  CHECK_THROWS_AS(parse(std::string("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,\0,0\n", 63)), ParseError);
  CHECK_THROWS_AS(read_glove_inputs("/nonexistent/g.csv"), IoError);
}

TEST_CASE("glove inputs: CR-only line endings and long cells give short one-line messages", "[serve][csv]") {
  const std::string cr = "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\r0.1,0.2,0.3,0.4\r";
  CHECK_THROWS_WITH(parse(cr), Catch::StartsWith("g.csv:1: lines end in a carriage return (CR) alone"));
  const std::string text = "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n" + std::string(100000, '1') +
                           "\r\x01,0.2,0.3,0.4\n";
  try {
    parse(text);
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    const std::string msg = e.what();
    CHECK(msg.size() < 200);
    CHECK_THAT(msg, Catch::EndsWith("got \"" + std::string(60, '1') + "...\" (100002 bytes)"));
  }
  try {
    parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1\r\x01,0.2,0.3,0.4\n");
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    CHECK_THAT(e.what(), Catch::EndsWith("got \"1\\r\\x01\""));
  }
}

#ifndef _WIN32  // /dev/zero is POSIX

TEST_CASE("glove inputs: /dev/zero is refused at the CSV line limit, naming the file", "[serve][csv]") {
  CHECK_THROWS_AS(read_glove_inputs("/dev/zero"), IoError);
  CHECK_THROWS_WITH(read_glove_inputs("/dev/zero"),
                    "/dev/zero: line 1 is longer than 64 KiB (65536 bytes), the limit for a line of a CSV file");
}

#endif

TEST_CASE("glove inputs: TimeStamp follows the recording rules, naming file, line and column", "[serve][csv]") {
  const std::string h = "TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
  const auto two = [&](const std::string& a, const std::string& b) {
    return h + a + ",0,0,0,0\n" + b + ",0,0,0,0\n";
  };
  CHECK(parse(two("0.05", "0.05")).timestamps == std::vector<double>{0.05, 0.05});  // a repeat is fine
  CHECK(parse(two("0.05", "0.050001")).rows() == 2);
  // Inputs may be NaN (the input policy replaces them); a time stamp may not.
  CHECK(std::isnan(parse(h + "0,nan,0,0,0\n").inputs(0, 0)));
  const struct {
    const char* a;
    const char* b;
    int line;
    const char* what;
  } cases[] = {
      {"nan", "0", 2, "expected a finite number of seconds"}, {"0", "nan", 3, "finite"},
      {"0", "inf", 3, "finite"},                                 {"0", "1e-310", 3, "a step of 1e-310 s"},
      {"1", "1.0000000001", 3, "a step of"},                     {"0.1", "0.05", 3, "time goes backwards"},
  };
  for (const auto& c : cases) {
    INFO(c.a << " then " << c.b);
    try {
      parse(two(c.a, c.b));
      FAIL("accepted");
    } catch (const ParseError& e) {
      const std::string what = e.what();
      CHECK_THAT(what, Catch::StartsWith("g.csv:" + std::to_string(c.line) + ": column 'TimeStamp': "));
      CHECK_THAT(what, Catch::Contains(c.what));
    }
  }
}
