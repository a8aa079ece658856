#include <catch2/catch.hpp>

#include <chrono>
#include <clocale>
#include <fstream>
#include <iterator>
#include <cmath>
#include <string>

#include "data/data_test_util.h"
#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/core/sha256.h"
#include "support/scratch_dir.h"
#ifndef _WIN32
#include "support/special_files.h"
#endif

using namespace handretarget;
using namespace handretarget::test;
using Catch::Contains;

namespace {

// A valid 3-finger file: header + 3 rows, '\n' line ends.
std::string tim_file(int rows = 3) {
  std::string s = header_for("TIM") + "\n";
  for (int r = 0; r < rows; ++r) s += row_for(27, 10.0 * r) + "\n";
  return s;
}

// The message must name file, line and column.
void check_where(const std::string& msg, int line, const std::string& column) {
  INFO(msg);
  CHECK(msg.rfind("t.csv:" + std::to_string(line) + ": ", 0) == 0);
  CHECK_THAT(msg, Contains("column '" + column + "'"));
}

// tim_file with cell `col` (0-based) of data row `r` (0-based) replaced.
std::string with_cell(int r, int col, const std::string& cell) {
  std::string s = header_for("TIM") + "\n";
  for (int k = 0; k < 3; ++k) {
    std::string line = row_for(27, 10.0 * k);
    if (k == r) {
      std::size_t start = 0;
      for (int c = 0; c < col; ++c) start = line.find(',', start) + 1;
      const std::size_t end = line.find(',', start);
      line.replace(start, end == std::string::npos ? std::string::npos : end - start, cell);
    }
    s += line + "\n";
  }
  return s;
}

}  // namespace

TEST_CASE("csv: a 3-finger file loads by name into layout order", "[data][csv]") {
  const Recording rec = parse_text(tim_file());
  CHECK(rec.source == "t.csv");
  CHECK(rec.layout.letters() == "TIM");
  REQUIRE(rec.rows() == 3);
  CHECK(rec.angles.cols() == 27);
  CHECK(rec.angles(2, 26) == 46.0);
  CHECK(rec.inputs(1, 3) == 0.4);
  CHECK(rec.timestamps.empty());
  CHECK(rec.lines == std::vector<long>{2, 3, 4});
  CHECK(rec.warnings.empty());
}

TEST_CASE("csv: columns in any order are mapped by name", "[data][csv]") {
  // Inputs first, TimeStamp last, middle before thumb.
  const HandLayout tim = HandLayout::from_letters("TIM");
  std::string h = "ThumbAbduction,MiddleClosure , IndexClosure,ThumbClosure";
  std::string r = "0.4,0.3,0.2,0.1";
  for (int i = 26; i >= 0; --i) {
    (h += ',') += tim.angle_column(i);  // not "," + ...: GCC 12 -Wrestrict false positive (bug 105329)
    (r += ',') += std::to_string(i);
  }
  h += ",TimeStamp";
  r += ",0.05";
  const Recording rec = parse_text(h + "\n" + r + "\n");
  CHECK(rec.layout.letters() == "TIM");
  for (int i = 0; i < 27; ++i) CHECK(rec.angles(0, i) == i);
  CHECK(rec.inputs(0, 0) == 0.1);
  CHECK(rec.inputs(0, 3) == 0.4);
  CHECK(rec.timestamps == std::vector<double>{0.05});
}

TEST_CASE("csv: the 5-finger logger header with TimeStamp", "[data][csv]") {
  std::string h = "TimeStamp, ";
  for (const auto& n : HandLayout::five_fingers().angle_columns()) h += n + ",";
  h += "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
  const Recording rec = parse_text(h + "0," + row_for(45, 0) + "\n0.05," + row_for(45, 1) + "\n");
  CHECK(rec.layout == HandLayout::five_fingers());
  CHECK(rec.timestamps == std::vector<double>{0.0, 0.05});
  CHECK(rec.angles(1, 44) == 45.0);
}

TEST_CASE("csv: fingers present decide the layout", "[data][csv]") {
  const Recording rec = parse_text(header_for("TRP") + "\n" + row_for(27, 0) + "\n");
  CHECK(rec.layout.letters() == "TRP");
}

TEST_CASE("csv: BOM, CRLF, blank trailing lines, spaces, '+' and exponents are accepted", "[data][csv]") {
  std::string crlf = tim_file();
  for (std::size_t p = 0; (p = crlf.find('\n', p)) != std::string::npos; p += 2) crlf.insert(p, 1, '\r');
  const Recording a = parse_text(std::string("\xEF\xBB\xBF").append(crlf).append("\r\n  \r\n\n"));
  CHECK(a.rows() == 3);
  CHECK(a.angles(2, 26) == 46.0);
  CHECK(a.inputs(2, 3) == 0.4);

  const Recording b = parse_text(with_cell(1, 0, " +1E-05 "));
  CHECK(b.angles(1, 0) == 1e-5);
}

TEST_CASE("csv: fccp guard: a file without a final newline loads its last row", "[data][csv][fccp]") {
  std::string text = tim_file();
  text.pop_back();
  const Recording rec = parse_text(text);
  REQUIRE(rec.rows() == 3);
  CHECK(rec.inputs(2, 3) == 0.4);
  CHECK(rec.lines.back() == 4);

  TempPath path("no_newline");
  write_text(path.str(), text);
  CHECK(load_recording(path.str()).rows() == 3);
}

TEST_CASE("csv: fccp guard: every prefix of a file parses or throws ParseError", "[data][csv][fccp]") {
  // Truncation anywhere must never crash or read past the data (the 2016 fccp last-line bug).
  const std::string text = "\xEF\xBB\xBF" + header_for("T") + "\r\n" + row_for(9, 1) + "\r\n" + row_for(9, 2);
  int parsed = 0;
  for (std::size_t n = 0; n <= text.size(); ++n) {
    try {
      const Recording rec = parse_text(text.substr(0, n));
      CHECK(rec.rows() >= 1);
      ++parsed;
    } catch (const ParseError&) {
    }
  }
  CHECK(parsed > 0);
}

TEST_CASE("csv: fccp guard: a NUL byte is an error, not a silently cut line", "[data][csv][fccp]") {
  std::string text = tim_file();
  text.insert(text.find("0.4\n") + 3, std::string(1, '\0') + ",9");
  const std::string msg = parse_error(text);
  CHECK_THAT(msg, Contains("t.csv:2:") && Contains("NUL"));
}

TEST_CASE("csv: missing columns are named", "[data][csv][errors]") {
  std::string h = header_for("TIM");
  h.erase(h.find("Joint2Iy, "), 10);
  const std::string msg = parse_error(h + "\n" + row_for(26, 0) + "\n");
  check_where(msg, 1, "Joint2Iy");
  CHECK_THAT(msg, Contains("missing") && Contains("index"));

  std::string h2 = header_for("TIM");
  h2.erase(h2.find("IndexClosure, "), 14);
  check_where(parse_error(h2 + "\n" + row_for(27, 0, "0,0,0") + "\n"), 1, "IndexClosure");

  check_where(parse_error("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,0,0\n"), 1, "Joint1Tx");
}

TEST_CASE("csv: a missing ThumbAbduction explains the 4 inputs and old logs", "[data][csv][errors]") {
  const std::string text = header_for("TIM", false) + "\n" + row_for(27, 0, "0.1,0.2,0.3") + "\n";
  const std::string msg = parse_error(text);
  check_where(msg, 1, "ThumbAbduction");
  CHECK_THAT(msg, Contains("4 inputs ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction"));
  CHECK_THAT(msg, Contains("old logs") && Contains("allow_missing_abduction"));

  CsvOptions opt;
  opt.allow_missing_abduction = true;
  opt.missing_abduction_value = 0.25;
  const Recording rec = parse_text(text, opt);
  CHECK(rec.inputs(0, 3) == 0.25);
  CHECK(rec.inputs(0, 2) == 0.3);
  REQUIRE(rec.warnings.size() == 1);
  CHECK_THAT(rec.warnings[0], Contains("ThumbAbduction") && Contains("0.25"));
}

TEST_CASE("csv: duplicate and unknown columns", "[data][csv][errors]") {
  const std::string dup = parse_error(header_for("TIM") + ", Joint1Ix\n" + row_for(27, 0) + ",1\n");
  check_where(dup, 1, "Joint1Ix");
  CHECK_THAT(dup, Contains("duplicate"));

  const std::string typo = parse_error(header_for("TIM") + ", thumbclosure\n" + row_for(27, 0) + ",1\n");
  check_where(typo, 1, "thumbclosure");
  CHECK_THAT(typo, Contains("unknown column") && Contains("did you mean 'ThumbClosure'?"));

  const std::string other = parse_error(header_for("TIM") + ", Wrist\n" + row_for(27, 0) + ",1\n");
  check_where(other, 1, "Wrist");
  CHECK_THAT(other, Contains("expected TimeStamp, Joint{1,2,3}{T,I,M,R,P}{x,y,z}"));

  const std::string joint = parse_error(header_for("TIM") + ", Joint4Ix\n" + row_for(27, 0) + ",1\n");
  check_where(joint, 1, "Joint4Ix");

  const std::string trailing = parse_error(header_for("TIM") + ",\n" + row_for(27, 0) + ",\n");
  check_where(trailing, 1, "");
  CHECK_THAT(trailing, Contains("empty column name"));
}

TEST_CASE("csv: bad cells name file, line and column and quote the cell", "[data][csv][errors]") {
  const std::string na = parse_error(with_cell(1, 9, "n/a"));
  check_where(na, 3, "Joint1Ix");
  CHECK_THAT(na, Contains("expected a number, got \"n/a\""));

  check_where(parse_error(with_cell(0, 0, "1.5abc")), 2, "Joint1Tx");
  check_where(parse_error(with_cell(0, 0, "1,5")), 2, "ThumbAbduction");  // decimal comma: ragged
  const std::string empty = parse_error(with_cell(2, 27, "  "));
  check_where(empty, 4, "ThumbClosure");
  CHECK_THAT(empty, Contains("empty cell"));

  for (const char* bad : {"nan", "NaN", "inf", "-Infinity"}) {
    const std::string msg = parse_error(with_cell(0, 4, bad));
    check_where(msg, 2, "Joint2Ty");
    CHECK_THAT(msg, Contains("finite") && Contains(std::string("\"") + bad + "\""));
  }
  check_where(parse_error(with_cell(0, 4, "1e400")), 2, "Joint2Ty");
}

TEST_CASE("csv: ragged rows say expected and got", "[data][csv][errors]") {
  const std::string shorter = parse_error(header_for("TIM") + "\n" + row_for(27, 0, "0.1,0.2,0.3") + "\n");
  check_where(shorter, 2, "ThumbAbduction");
  CHECK_THAT(shorter, Contains("expected 31 cells, got 30"));

  const std::string longer = parse_error(tim_file() + row_for(27, 0) + ",7\n");
  check_where(longer, 5, "ThumbAbduction");
  CHECK_THAT(longer, Contains("expected 31 cells, got 32"));
}

TEST_CASE("csv: empty file, header only, blank first line", "[data][csv][errors]") {
  for (const std::string& empty : {std::string(""), std::string("\xEF\xBB\xBF"), std::string("\n\n \r\n")}) {
    const std::string msg = parse_error(empty);
    CHECK_THAT(msg, Contains("t.csv:1:") && Contains("empty file"));
  }
  CHECK_THAT(parse_error(header_for("TIM") + "\n"), Contains("t.csv:1:") && Contains("header only"));
  CHECK_THAT(parse_error(header_for("TIM") + "\r\n\r\n"), Contains("header only"));
  CHECK_THAT(parse_error(std::string("\n").append(tim_file())), Contains("t.csv:1:") && Contains("first line is blank"));
}

TEST_CASE("csv: a blank line inside the data is an error", "[data][csv][errors]") {
  const std::string text = header_for("TIM") + "\n" + row_for(27, 0) + "\n\n" + row_for(27, 1) + "\n";
  CHECK_THAT(parse_error(text), Contains("t.csv:3:") && Contains("blank line") && Contains("line 4"));
}

TEST_CASE("csv: inputs outside 0..1 beyond the tolerance are errors, within it clamped", "[data][csv][errors]") {
  const std::string high = parse_error(with_cell(1, 28, "1.01"));
  check_where(high, 3, "IndexClosure");
  CHECK_THAT(high, Contains("1.01") && Contains("outside [0, 1]"));
  check_where(parse_error(with_cell(0, 30, "-0.5")), 2, "ThumbAbduction");

  const Recording rec = parse_text(with_cell(0, 27, "1.0005") + "");
  CHECK(rec.inputs(0, 0) == 1.0);
  const Recording low = parse_text(with_cell(2, 29, "-0.0004"));
  CHECK(low.inputs(2, 2) == 0.0);
  REQUIRE(low.warnings.size() == 1);
  CHECK_THAT(low.warnings[0], Contains("clamped 1"));

  CsvOptions strict;
  strict.input_tolerance = 0.0;
  check_where(parse_error(with_cell(0, 27, "1.0005"), strict), 2, "ThumbClosure");
}

TEST_CASE("csv: TimeStamp must not go backwards", "[data][csv][errors]") {
  const std::string h = header_for("T", true, true) + "\n";
  const std::string ok = h + "0," + row_for(9, 0) + "\n0.05," + row_for(9, 0) + "\n0.05," + row_for(9, 0) + "\n";
  CHECK(parse_text(ok).timestamps == std::vector<double>{0.0, 0.05, 0.05});
  const std::string back = h + "0," + row_for(9, 0) + "\n0.10," + row_for(9, 0) + "\n0.05," + row_for(9, 0) + "\n";
  const std::string msg = parse_error(back);
  check_where(msg, 4, "TimeStamp");
  CHECK_THAT(msg, Contains("backwards") && Contains("line 3"));
}

TEST_CASE("csv: TimeStamp is finite, and consecutive stamps are equal or at least kMinTimeStepS apart",
          "[data][csv][errors]") {
  const std::string h = header_for("T", true, true) + "\n";
  const auto two = [&](const std::string& a, const std::string& b) {
    return h + a + "," + row_for(9, 0) + "\n" + b + "," + row_for(9, 0) + "\n";
  };
  CHECK(parse_text(two("1", "1.000001")).timestamps.size() == 2);  // exactly the smallest step
  CHECK(parse_text(two("1e300", "1e300")).timestamps.size() == 2);
  for (const char* step : {"1e-310", "5e-324", "1e-7", "9.99e-7"}) {
    INFO(step);
    const std::string msg = parse_error(two("0", step));
    check_where(msg, 3, "TimeStamp");
    CHECK_THAT(msg, Contains("a step of") && Contains("line 2") && Contains("at least 1e-06 s apart"));
  }
  for (const char* bad : {"nan", "inf", "-inf"}) {
    INFO(bad);
    const std::string msg = parse_error(two("0", bad));
    check_where(msg, 3, "TimeStamp");
  }
}

TEST_CASE("csv: angles outside (-180, 180) are wrapped, and the loader says so", "[data][csv]") {
  Recording rec = parse_text(with_cell(0, 0, "350"));
  CHECK(rec.angles(0, 0) == Approx(-10.0));
  REQUIRE(rec.warnings.size() == 1);
  CHECK_THAT(rec.warnings[0], Contains("wrapped 1"));
  CHECK(parse_text(with_cell(0, 0, "180")).angles(0, 0) == 180.0);
  CHECK(parse_text(with_cell(0, 0, "-180")).angles(0, 0) == 180.0);
  CHECK(parse_text(with_cell(0, 0, "540")).angles(0, 0) == 180.0);
  CHECK(parse_text(with_cell(0, 0, "-190")).angles(0, 0) == Approx(170.0));
  CHECK(parse_text(with_cell(0, 0, "720.5")).angles(0, 0) == Approx(0.5));

  CHECK(wrap_degrees(-180.0) == 180.0);
  CHECK(wrap_degrees(-179.99999999f) == 180.0f);
  CHECK(wrap_degrees(179.5f) == 179.5f);
}

TEST_CASE("csv: skip_bad_rows drops bad rows with a warning each, never silently", "[data][csv]") {
  CsvOptions opt;
  opt.skip_bad_rows = true;
  const std::string text = with_cell(1, 3, "oops");
  const Recording rec = parse_text(text, opt);
  CHECK(rec.rows() == 2);
  CHECK(rec.lines == std::vector<long>{2, 4});
  REQUIRE(rec.warnings.size() == 2);
  CHECK_THAT(rec.warnings[0], Contains("t.csv:3: column 'Joint2Tx'"));
  CHECK_THAT(rec.warnings[1], Contains("skipped 1 bad rows"));

  const std::string all_bad = header_for("T") + "\nx," + row_for(8, 0) + "\n";
  CHECK_THAT(parse_error(all_bad, opt), Contains("no valid data rows"));
}

TEST_CASE("csv: write then load round-trips exactly, with the logger's header", "[data][csv][io]") {
  SynthOptions so;
  so.rows = 50;
  so.seed = 3;
  Recording rec = synthesize(so);
  rec.angles(0, 0) = 0.1 + 1e-12;  // not a float: must still come back exactly
  rec.inputs(0, 1) = 1.0 / 3.0;
  TempPath path("roundtrip");
  write_recording(path.str(), rec);

  const std::string text = read_text(path.str());
  std::string expected = "TimeStamp, ";
  for (const auto& n : HandLayout::five_fingers().angle_columns()) expected += n + ",";
  expected += "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
  CHECK(text.substr(0, expected.size()) == expected);

  const Recording back = load_recording(path.str());
  CHECK(back.layout == rec.layout);
  CHECK(back.angles == rec.angles);
  CHECK(back.inputs == rec.inputs);
  CHECK(back.timestamps == rec.timestamps);
  CHECK(back.lines == rec.lines);

  rec.timestamps.clear();
  write_recording(path.str(), rec);
  CHECK(read_text(path.str()).rfind("Joint1Tx,Joint1Ty,", 0) == 0);
  CHECK(load_recording(path.str()).timestamps.empty());
}

TEST_CASE("csv: numbers are written with '.' whatever the C locale", "[data][csv][io]") {
  Recording rec = parse_text(tim_file(1));
  rec.angles(0, 0) = 1.5;
  TempPath path("locale");
  const std::string old = std::setlocale(LC_ALL, nullptr);
  const bool switched = std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr;
  write_recording(path.str(), rec);
  const Recording back = load_recording(path.str());
  std::setlocale(LC_ALL, old.c_str());
  CHECK(back.angles(0, 0) == 1.5);
  CHECK_THAT(read_text(path.str()), Contains("\n1.5,"));
  if (!switched) WARN("de_DE.UTF-8 locale not installed; checked under the current locale only");
}

TEST_CASE("csv: write_recording checks shapes", "[data][csv][io]") {
  Recording rec = parse_text(tim_file(2));
  rec.timestamps = {0.0};
  TempPath path("bad_shape");
  CHECK_THROWS_AS(write_recording(path.str(), rec), ShapeError);
  rec.timestamps.clear();
  rec.angles(1, 3) = std::nan("");
  CHECK_THROWS_WITH(write_recording(path.str(), rec), Contains("Joint2Tx"));
}

TEST_CASE("csv: file errors and layout mismatches", "[data][csv][io]") {
  CHECK_THROWS_WITH(load_recording("/nonexistent/dir/x.csv"), Contains("/nonexistent/dir/x.csv"));
  CHECK_THROWS_AS(load_recording("/nonexistent/dir/x.csv"), IoError);

  TempPath a("layout_a"), b("layout_b");
  write_text(a.str(), tim_file());
  write_text(b.str(), header_for("TI") + "\n" + row_for(18, 0) + "\n");
  CHECK(load_recordings({a.str(), a.str()}).size() == 2);
  try {
    load_recordings({a.str(), b.str()});
    FAIL("expected a layout mismatch");
  } catch (const ParseError& e) {
    CHECK_THAT(e.what(), Contains(a.str()) && Contains(b.str()) && Contains("\"TI\"") && Contains("\"TIM\""));
  }

  // A bad file reports its own name.
  write_text(b.str(), with_cell(0, 2, "?"));
  CHECK_THROWS_WITH(load_recording(b.str()), Contains(b.str() + ":2: column 'Joint1Tz'"));
}

TEST_CASE("csv: messages quote user content short, on one printable line", "[data][csv][errors]") {
  // A 10 MB header cell: the message shows 60 bytes of it and its size, not 10 MB.
  const std::string huge(10'000'000, 'J');
  const std::string big = parse_error(header_for("TIM") + "," + huge + "\n" + row_for(27, 0) + ",1\n");
  INFO(big.substr(0, 300));
  CHECK(big.size() < 400);
  CHECK_THAT(big, Contains("column '" + std::string(60, 'J') + "...' (10000000 bytes): unknown column"));
  // Control bytes inside a header cell are escaped: no raw CR, tab or escape in the message.
  const std::string ctrl = parse_error(header_for("TIM") + ",Wr\rist\t\x1b\n" + row_for(27, 0) + ",1\n");
  CHECK_THAT(ctrl, Contains("column 'Wr\\rist\\t\\x1b': unknown column"));
  CHECK(ctrl.find_first_of("\r\t\x1b\n") == std::string::npos);
  // A long data cell.
  const std::string cell = parse_error(with_cell(1, 9, std::string(5000, '7') + "x"));
  CHECK(cell.size() < 300);
  CHECK_THAT(cell, Contains("got \"" + std::string(60, '7') + "...\" (5001 bytes)"));
}

TEST_CASE("csv: a file with CR-only line endings says so", "[data][csv][errors]") {
  std::string text = tim_file();
  for (char& c : text) {
    if (c == '\n') c = '\r';
  }
  const std::string msg = parse_error(text);
  CHECK(msg.rfind("t.csv:1: lines end in a carriage return (CR) alone", 0) == 0);
  CHECK_THAT(msg, Contains("LF or CRLF"));
  CHECK(msg.find('\r') == std::string::npos);
  // CRLF stays fine.
  std::string crlf;
  for (char c : tim_file()) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  CHECK(parse_recording("t.csv", crlf.data(), crlf.data() + crlf.size()).rows() == 3);
}

TEST_CASE("csv: a directory is not a file", "[data][csv][errors]") {
  const std::string dir = std::filesystem::temp_directory_path().string();
  CHECK_THROWS_AS(load_recording(dir), IoError);
  CHECK_THROWS_WITH(load_recording(dir), dir + ": is a directory, not a file");
}

#ifndef _WIN32  // /dev/zero and FIFOs are POSIX

TEST_CASE("csv: /dev/zero and a line longer than 64 KiB are refused as they are read, naming the limit",
          "[data][csv][errors]") {
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_AS(load_recording("/dev/zero"), IoError);
  CHECK_THROWS_WITH(load_recording("/dev/zero"),
                    "/dev/zero: line 1 is longer than 64 KiB (65536 bytes), the limit for a line of a CSV file");
  test::ScratchDir d("csv-limits");
  // A 64 KiB line is read (and then judged by the parser); one byte more is not read on.
  const std::string header = "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction";
  const std::string path = d / "long.csv";
  {
    std::ofstream(path) << header << "\n" << std::string(65536, ' ') << "\n";
  }
  CHECK_THROWS_WITH(load_recording(path), !Catch::Contains("longer than"));
  {
    std::ofstream(path) << header << "\n" << std::string(65537, ' ') << "\n";
  }
  CHECK_THROWS_WITH(load_recording(path), path + ": line 2 is longer than 64 KiB (65536 bytes), the limit for a line "
                                                 "of a CSV file");
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 2.0);
}

TEST_CASE("csv: a recording read from a pipe records the hash and size of the bytes it parsed", "[data][csv]") {
  test::ScratchDir d("csv-pipe");
  const std::string file = d / "x.csv";
  write_recording(file, synthesize({.fingers = 3, .rows = 40, .seed = 3}));
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string fifo = d / "x.fifo";
  test::make_fifo(fifo);
  test::FifoWriter w(fifo, test::FifoWriter::once(bytes));
  const Recording r = load_recording(fifo);
  CHECK(r.rows() == 40);
  CHECK(r.source_bytes == bytes.size());
  CHECK(r.source_sha256 == sha256_hex(bytes));
  const Recording from_file = load_recording(file);
  CHECK(from_file.source_sha256 == r.source_sha256);
  const Recording parsed = parse_recording("mem", bytes.data(), bytes.data() + bytes.size());
  CHECK(parsed.source_sha256 == r.source_sha256);
  CHECK(parsed.source_bytes == bytes.size());
}

#endif
