#include "handretarget/data/csv.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string_view>

// NOTE: Debian's libfccp-dev is a 2016 snapshot of fast-cpp-csv-parser with three known problems;
// this file is its only user, and guards each one:
//  1. A last line without '\n' makes next_line() read buffer[data_end], an uninitialised byte;
//     when that byte happens to be '\n' the reader walks past the data (a crash, or garbage rows).
//     We always hand LineReader bytes we own, and append a '\n' when the input lacks one, so the
//     buggy branch is never taken (tests: "no final newline", "every prefix" in csv_test.cpp).
//  2. Under CSV_IO_NO_THREAD the header uses std::numeric_limits without including <limits>.
//     We include <limits> first. We do NOT define CSV_IO_NO_THREAD: LineReader's layout depends
//     on it, so a second translation unit including csv.h without it would be an ODR violation.
//     The reader thread only starts for inputs over 32 MiB.
//  3. Every LineReader allocates a 48 MiB buffer (3 x 2^24 bytes, uninitialised, so only the
//     pages touched are committed). We use one reader per file; fuzzing throughput suffers from
//     it (see RELIABILITY.md 5), so fuzz with small inputs.
// We also reject NUL bytes up front: next_line() returns a C string, so a NUL would silently cut
// a line short. CSVReader needs the column count at compile time, so cells are split and
// parsed here, strictly and locale-independently (std::from_chars / std::to_chars).
#include <limits>
// fccp's header copies the file name with strncpy into a fixed buffer, which GCC 12 reports as
// possible truncation (-Wstringop-truncation); it is the library's own bounded copy, not ours.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#endif
#include <libfccp/csv.h>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/core/quote.h"
#include "handretarget/core/sha256.h"

namespace handretarget {

namespace {

constexpr std::string_view kLetters = "TIMRP";
constexpr int kMaxAngles = 5 * kAnglesPerFinger;
constexpr const char* kFourInputs =
    "the model needs 4 inputs ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction";

enum class Kind { kTime, kAngle, kInput };

struct Column {
  std::string name;
  Kind kind;
  int index;  // kAngle: index into the 5-finger TIMRP angle list; kInput: 0..3
};

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>((c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c);
  return out;
}

// A cell as shown in a message: quoted, non-printable bytes escaped, long cells cut.
std::string quoted(std::string_view s) { return quote_excerpt(s, '"'); }

std::string where(const std::string& name, long line) { return name + ":" + std::to_string(line) + ": "; }

std::string number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::string time_stamp_problem(double t, bool first, double prev, long previous_line) {
  if (!std::isfinite(t)) return "column 'TimeStamp': expected a finite number of seconds, got " + number_text(t);
  if (first) return "";
  if (t < prev) {
    return "column 'TimeStamp': time goes backwards: " + number_text(t) + " after " + number_text(prev) +
           " at line " + std::to_string(previous_line) + "; TimeStamp must not decrease";
  }
  // Less a millionth of the limit: decimal stamps 1 us apart (1 and 1.000001) differ by
  // 9.99999999917e-07 in double, and count as 1 us.
  if (t > prev && t - prev < kMinTimeStepS * (1.0 - 1e-6)) {
    return "column 'TimeStamp': a step of " + number_text(t - prev) + " s after " + number_text(prev) +
           " at line " + std::to_string(previous_line) + "; consecutive stamps must be equal or at least " +
           number_text(kMinTimeStepS) + " s apart";
  }
  return "";
}

namespace {

// 5-finger angle index of "Joint2Iy", or -1.
int joint_column_index(std::string_view name) {
  if (name.size() != 8 || name.substr(0, 5) != "Joint") return -1;
  const char joint = name[5];
  const auto finger = kLetters.find(name[6]);
  const char axis = name[7];
  if (joint < '1' || joint > '3' || finger == std::string_view::npos) return -1;
  if (axis != 'x' && axis != 'y' && axis != 'z') return -1;
  return static_cast<int>(finger) * kAnglesPerFinger + (joint - '1') * kAnglesPerJoint + (axis - 'x');
}

std::string joint_column_name(int index5) {
  return HandLayout::five_fingers().angle_column(index5);
}

std::string unknown_column_hint(std::string_view name) {
  const std::string low = lower(name);
  if (low == "timestamp" || low == "time") return "; did you mean 'TimeStamp'?";
  for (const auto& input : kInputColumns) {
    if (low == lower(input)) return "; did you mean '" + input + "'?";
  }
  for (int i = 0; i < kMaxAngles; ++i) {
    const std::string joint = joint_column_name(i);
    if (low == lower(joint)) return "; did you mean '" + joint + "'?";
  }
  return "; expected TimeStamp, Joint{1,2,3}{T,I,M,R,P}{x,y,z}, ThumbClosure, IndexClosure, "
         "MiddleClosure, ThumbAbduction";
}

enum class NumberError { kNone, kEmpty, kNotANumber, kNotFinite, kOutOfRange };

NumberError parse_number(std::string_view cell, double& out) {
  cell = trim(cell);
  if (cell.empty()) return NumberError::kEmpty;
  // from_chars rejects a leading '+', which some writers emit.
  if (cell.size() > 1 && cell[0] == '+' && cell[1] != '-' && cell[1] != '+') cell.remove_prefix(1);
  const char* end = cell.data() + cell.size();
  const auto r = std::from_chars(cell.data(), end, out, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) return NumberError::kOutOfRange;
  if (r.ec != std::errc() || r.ptr != end) return NumberError::kNotANumber;
  if (!std::isfinite(out)) return NumberError::kNotFinite;
  return NumberError::kNone;
}

struct Header {
  std::vector<Column> columns;
  HandLayout layout;
  std::array<int, kMaxAngles> layout_index{};  // 5-finger index -> layout index, -1 if absent
  bool has_time = false;
  bool has_abduction = true;
};

Header parse_header(const std::string& name, long line, std::string_view text,
                    const CsvOptions& options) {
  Header h;
  const std::string at = where(name, line);
  std::array<int, kMaxAngles> angle_pos;
  angle_pos.fill(-1);
  std::array<int, kGloveInputs> input_pos;
  input_pos.fill(-1);
  int time_pos = -1;

  std::size_t start = 0;
  for (int pos = 1;; ++pos) {
    const std::size_t comma = text.find(',', start);
    const std::string_view raw = text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    const std::string_view cname = trim(raw);
    Column col{std::string(cname), Kind::kTime, 0};
    int* slot = nullptr;
    if (cname.empty()) {
      throw ParseError(at + "column '' (position " + std::to_string(pos) +
                       "): empty column name; a stray or trailing comma in the header?");
    } else if (cname == "TimeStamp") {
      slot = &time_pos;
    } else if (const int j = joint_column_index(cname); j >= 0) {
      col.kind = Kind::kAngle;
      col.index = j;
      slot = &angle_pos[j];
    } else {
      const auto it = std::find(kInputColumns.begin(), kInputColumns.end(), cname);
      if (it == kInputColumns.end()) {
        throw ParseError(at + "column " + quote_excerpt(cname) + ": unknown column" +
                         unknown_column_hint(cname));
      }
      col.kind = Kind::kInput;
      col.index = static_cast<int>(it - kInputColumns.begin());
      slot = &input_pos[col.index];
    }
    if (*slot >= 0) {
      throw ParseError(at + "column '" + col.name + "': duplicate column (positions " +
                       std::to_string(*slot) + " and " + std::to_string(pos) + ")");
    }
    *slot = pos;
    h.columns.push_back(std::move(col));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }

  std::string letters;
  for (int f = 0; f < 5; ++f) {
    int present = 0;
    int first_missing = -1;
    for (int k = 0; k < kAnglesPerFinger; ++k) {
      const int j = f * kAnglesPerFinger + k;
      if (angle_pos[j] >= 0) {
        ++present;
      } else if (first_missing < 0) {
        first_missing = j;
      }
    }
    if (present == kAnglesPerFinger) {
      letters += kLetters[f];
    } else if (present > 0) {
      const std::string finger = HandLayout::five_fingers().finger_name(f);
      throw ParseError(at + "column '" + joint_column_name(first_missing) + "': missing; finger " +
                       finger + " has " + std::to_string(present) +
                       " of its 9 columns Joint{1,2,3}" + kLetters[f] +
                       "{x,y,z}, and a finger needs all of them");
    }
  }
  if (letters.empty()) {
    throw ParseError(at + "column 'Joint1Tx': missing; the header has no joint columns "
                          "Joint{1,2,3}{T,I,M,R,P}{x,y,z} at all");
  }
  h.layout = HandLayout::from_letters(letters);
  h.layout_index.fill(-1);
  for (int i = 0, f = 0; f < h.layout.n_fingers(); ++f) {
    const int f5 = static_cast<int>(kLetters.find(letters[f]));
    for (int k = 0; k < kAnglesPerFinger; ++k) h.layout_index[f5 * kAnglesPerFinger + k] = i++;
  }

  for (int k = 0; k < kGloveInputs; ++k) {
    if (input_pos[k] >= 0) continue;
    if (k == 3 && options.allow_missing_abduction) {
      h.has_abduction = false;
      continue;
    }
    std::string msg = at + "column '" + kInputColumns[k] + "': missing; " + kFourInputs;
    if (k == 3) {
      msg += "; old logs (3 inputs, e.g. hand_dataset_2_no_abduction.csv) lack ThumbAbduction: "
             "re-record with the newer logger, or fill it with a constant (handretarget-train "
             "--missing-abduction 0.5, or CsvOptions::allow_missing_abduction)";
    }
    throw ParseError(msg);
  }
  h.has_time = time_pos >= 0;
  return h;
}

bool is_blank(std::string_view s) { return trim(s).empty(); }

// Row-major storage while reading; turned into matrices only once everything is valid.
struct Rows {
  std::vector<double> angles;
  std::vector<double> inputs;
  std::vector<double> timestamps;
  std::vector<long> lines;
  long wrapped = 0;
  long clamped = 0;
  long skipped = 0;
};

// Parses one data line into `rows`. Returns an empty string, or the error message (rows untouched).
std::string parse_row(const std::string& name, long line, std::string_view text, const Header& h,
                      const CsvOptions& options, std::vector<std::string_view>& cells, Rows& rows) {
  cells.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(text.substr(start));
      break;
    }
    cells.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  const std::size_t n = h.columns.size();
  if (cells.size() != n) {
    const std::string col = cells.size() < n ? h.columns[cells.size()].name : h.columns.back().name;
    return where(name, line) + "column '" + col + "': ragged row: expected " + std::to_string(n) +
           " cells, got " + std::to_string(cells.size()) +
           (cells.size() < n ? " (this is the first missing column)" : " (extra cells after it)");
  }

  double angles[kMaxAngles];
  double inputs[kGloveInputs] = {0, 0, 0, options.missing_abduction_value};
  double time = 0.0;
  long wrapped = 0;
  long clamped = 0;
  for (std::size_t c = 0; c < n; ++c) {
    const Column& col = h.columns[c];
    double v = 0.0;
    const NumberError err = parse_number(cells[c], v);
    if (err != NumberError::kNone) {
      std::string msg = where(name, line) + "column '" + col.name + "': ";
      switch (err) {
        case NumberError::kEmpty: msg += "empty cell; expected a number"; break;
        case NumberError::kNotFinite: msg += "expected a finite number, got " + quoted(trim(cells[c])); break;
        case NumberError::kOutOfRange: msg += "number out of range, got " + quoted(trim(cells[c])); break;
        default: msg += "expected a number, got " + quoted(trim(cells[c])); break;
      }
      return msg;
    }
    switch (col.kind) {
      case Kind::kTime:
        time = v;
        break;
      case Kind::kAngle: {
        const double w = wrap_degrees(v);
        if (w != v) ++wrapped;
        angles[h.layout_index[col.index]] = w;
        break;
      }
      case Kind::kInput:
        if (v < -options.input_tolerance || v > 1.0 + options.input_tolerance) {
          return where(name, line) + "column '" + col.name + "': input " + number_text(v) +
                 " is outside [0, 1] (tolerance " + number_text(options.input_tolerance) +
                 "); glove inputs are normalised to [0, 1]";
        }
        if (v < 0.0 || v > 1.0) ++clamped;
        inputs[col.index] = std::clamp(v, 0.0, 1.0);
        break;
    }
  }
  if (h.has_time) {
    const bool first = rows.timestamps.empty();
    const std::string bad = time_stamp_problem(time, first, first ? 0.0 : rows.timestamps.back(),
                                               first ? 0 : rows.lines.back());
    if (!bad.empty()) return where(name, line) + bad;
  }

  const int n_angles = h.layout.n_angles();
  rows.angles.insert(rows.angles.end(), angles, angles + n_angles);
  rows.inputs.insert(rows.inputs.end(), inputs, inputs + kGloveInputs);
  if (h.has_time) rows.timestamps.push_back(time);
  rows.lines.push_back(line);
  rows.wrapped += wrapped;
  rows.clamped += clamped;
  return {};
}

Recording parse_owned(const std::string& name, std::string& data, const CsvOptions& options) {
  if (const auto cr = data.find('\r'); cr != std::string::npos && data.find('\n') == std::string::npos &&
                                         cr + 1 < data.size()) {
    throw ParseError(where(name, 1) + "lines end in a carriage return (CR) alone, without a line feed "
                                      "(classic Mac line endings); save the file with LF or CRLF line endings");
  }
  // Guard for fccp bug 1 (see the NOTE at the top).
  if (data.empty() || data.back() != '\n') data.push_back('\n');
  if (const auto nul = data.find('\0'); nul != std::string::npos) {
    const long line = 1 + static_cast<long>(std::count(data.begin(), data.begin() + nul, '\n'));
    throw ParseError(where(name, line) + "NUL byte in the file; this is not a text CSV file");
  }

  Recording rec;
  rec.source = name;
  Rows rows;
  try {
    io::LineReader reader(name, data.data(), data.data() + data.size());
    const char* first = reader.next_line();  // skips a UTF-8 BOM itself
    if (first == nullptr || is_blank(first)) {
      // Blank lines only is an empty file; a blank line before content is a missing header.
      while (const char* more = reader.next_line()) {
        if (!is_blank(more)) {
          throw ParseError(where(name, 1) + "the first line is blank; expected the header line "
                                            "(e.g. 'TimeStamp, Joint1Tx, Joint1Ty, ...')");
        }
      }
      throw ParseError(where(name, 1) + "empty file; expected a header line such as "
                                        "'TimeStamp, Joint1Tx, Joint1Ty, ...' and data rows");
    }
    const Header header = parse_header(name, reader.get_file_line(), first, options);
    rec.layout = header.layout;

    std::vector<std::string_view> cells;
    cells.reserve(header.columns.size() + 1);
    long blank_line = 0;  // first blank line seen since the last row; fine only if nothing follows
    const auto fail = [&](std::string msg) {
      if (!options.skip_bad_rows) throw ParseError(msg);
      ++rows.skipped;
      if (rec.warnings.size() < 20) rec.warnings.push_back("skipped: " + std::move(msg));
    };
    while (const char* text = reader.next_line()) {
      const long line = reader.get_file_line();
      if (is_blank(text)) {
        if (blank_line == 0) blank_line = line;
        continue;
      }
      if (blank_line != 0) {
        fail(where(name, blank_line) + "blank line inside the data (more rows follow at line " +
             std::to_string(line) + ")");
        blank_line = 0;
      }
      std::string err = parse_row(name, line, text, header, options, cells, rows);
      if (!err.empty()) fail(std::move(err));
    }
    if (rows.lines.empty()) {
      if (rows.skipped > 0) {
        throw ParseError(where(name, 1) + "no valid data rows: all " + std::to_string(rows.skipped) +
                         " were bad; first: " + rec.warnings.front());
      }
      throw ParseError(where(name, 1) + "header only: no data rows follow");
    }
    if (!header.has_abduction) {
      rec.warnings.push_back(name + ": column 'ThumbAbduction' is missing; filled with " +
                             number_text(options.missing_abduction_value) +
                             " (allow_missing_abduction): the model's 4th input is a constant");
    }
  } catch (const io::error::base& e) {
    // fccp's own errors (a line over 16 MiB); its message names file and line.
    throw ParseError(name + ": " + e.what());
  }

  const long n = static_cast<long>(rows.lines.size());
  const int n_angles = rec.layout.n_angles();
  rec.angles = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      rows.angles.data(), n, n_angles);
  rec.inputs = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      rows.inputs.data(), n, kGloveInputs);
  rec.timestamps = std::move(rows.timestamps);
  rec.lines = std::move(rows.lines);
  if (rows.skipped > 0) {
    rec.warnings.push_back(name + ": skipped " + std::to_string(rows.skipped) + " bad rows" +
                           (rows.skipped > 20 ? " (first 20 listed)" : ""));
  }
  if (rows.wrapped > 0) {
    rec.warnings.push_back(name + ": wrapped " + std::to_string(rows.wrapped) +
                           " angle cells from outside (-180, 180] (e.g. Unity's 0..360)");
  }
  if (rows.clamped > 0) {
    rec.warnings.push_back(name + ": clamped " + std::to_string(rows.clamped) +
                           " input cells slightly outside [0, 1] (within the tolerance)");
  }
  return rec;
}

// The shortest text that reads back to exactly v (std::to_chars, locale-independent). Values
// that came from text (a loaded file, the synthetic generator's 7 significant digits) stay short.
void append_number(std::string& out, double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void check_finite(const Eigen::MatrixXd& m, const std::vector<std::string>& names, const char* what) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!std::isfinite(m(r, c))) {
        throw ShapeError(std::string("write_recording: ") + what + " row " + std::to_string(r) +
                         " column '" + names[c] + "' is not finite; the loader would reject it");
      }
    }
  }
}

}  // namespace

double wrap_degrees(double deg) {
  if (deg > -180.0 && deg <= 180.0) return deg;
  double r = std::fmod(deg, 360.0);  // exact, in (-360, 360)
  if (r <= -180.0) r += 360.0;
  if (r > 180.0) r -= 360.0;
  return r;
}

float wrap_degrees(float deg) {
  const float r = static_cast<float>(wrap_degrees(static_cast<double>(deg)));
  return r == -180.0f ? 180.0f : r;
}

Recording parse_recording(const std::string& name, const char* begin, const char* end,
                          const CsvOptions& options) {
  std::string data(begin, end);
  const std::string sha = sha256_hex(data);
  Recording rec = parse_owned(name, data, options);
  rec.source_sha256 = sha;
  rec.source_bytes = static_cast<std::uint64_t>(end - begin);
  return rec;
}

Recording load_recording(const std::string& path, const CsvOptions& options) {
  std::string data = read_file(path, kCsvReadLimit);
  const std::string sha = sha256_hex(data);
  const std::uint64_t size = data.size();
  Recording rec = parse_owned(path, data, options);
  rec.source_sha256 = sha;
  rec.source_bytes = size;
  return rec;
}

std::vector<Recording> load_recordings(const std::vector<std::string>& paths, const CsvOptions& options) {
  std::vector<Recording> out;
  out.reserve(paths.size());
  for (const auto& path : paths) {
    Recording rec = load_recording(path, options);
    if (!out.empty() && !(rec.layout == out.front().layout)) {
      throw ParseError(path + ": layout \"" + rec.layout.letters() + "\" (" +
                       std::to_string(rec.layout.n_angles()) + " angles) differs from " +
                       out.front().source + "'s \"" + out.front().layout.letters() + "\" (" +
                       std::to_string(out.front().layout.n_angles()) +
                       " angles); all recordings must have the same fingers");
    }
    out.push_back(std::move(rec));
  }
  return out;
}

void write_recording(const std::string& path, const Recording& rec) {
  const long n = rec.rows();
  const int n_angles = rec.layout.n_angles();
  if (n_angles == 0 || rec.inputs.cols() != kGloveInputs || rec.angles.rows() != n ||
      rec.angles.cols() != n_angles ||
      (!rec.timestamps.empty() && static_cast<long>(rec.timestamps.size()) != n)) {
    throw ShapeError("write_recording: inputs is [" + std::to_string(rec.inputs.rows()) + "," +
                     std::to_string(rec.inputs.cols()) + "], angles is [" +
                     std::to_string(rec.angles.rows()) + "," + std::to_string(rec.angles.cols()) +
                     "], timestamps has " + std::to_string(rec.timestamps.size()) +
                     "; expected [N,4], [N," + std::to_string(n_angles) + "] for layout \"" +
                     rec.layout.letters() + "\" and 0 or N timestamps");
  }
  const std::vector<std::string> angle_names = rec.layout.angle_columns();
  check_finite(rec.angles, angle_names, "angles");
  check_finite(rec.inputs, kInputColumns, "inputs");
  const bool with_time = !rec.timestamps.empty();
  for (double t : rec.timestamps) {
    if (!std::isfinite(t)) throw ShapeError("write_recording: a TimeStamp is not finite");
  }

  std::string out;
  out.reserve(static_cast<std::size_t>(n + 1) * static_cast<std::size_t>(n_angles + 5) * 12);
  // The 5-finger logger's header: one space after the first comma only.
  if (with_time) out += "TimeStamp, ";
  for (int i = 0; i < n_angles; ++i) out += angle_names[i] + ",";
  for (int k = 0; k < kGloveInputs; ++k) out += kInputColumns[k] + (k + 1 < kGloveInputs ? "," : "\n");
  for (long r = 0; r < n; ++r) {
    if (with_time) {
      append_number(out, rec.timestamps[r]);
      out += ',';
    }
    for (int i = 0; i < n_angles; ++i) {
      append_number(out, rec.angles(r, i));
      out += ',';
    }
    for (int k = 0; k < kGloveInputs; ++k) {
      append_number(out, rec.inputs(r, k));
      out += k + 1 < kGloveInputs ? ',' : '\n';
    }
  }

  write_file_atomically(path, out);
}

}  // namespace handretarget
