#include "handretarget/serve/glove_inputs.h"

#include <array>
#include <charconv>
#include <string_view>

#include "handretarget/core/errors.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/hand_layout.h"
#include "handretarget/io/atomic_file.h"

namespace handretarget {

namespace {

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits on ',' into cells (no quoting: the logger writes plain numbers and names).
void split_cells(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                            : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

std::string where(const std::string& name, long line) { return name + ":" + std::to_string(line) + ": "; }

double parse_number(std::string_view cell, const std::string& name, long line, const std::string& column) {
  double v = 0.0;
  std::string_view s = cell;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) {
    throw ParseError(where(name, line) + "column '" + column + "': expected a number, got " +
                     quote_excerpt(cell, '"'));
  }
  return v;
}

}  // namespace

GloveInputs parse_glove_inputs(const std::string& name, const char* begin, const char* end) {
  const std::string_view text(begin, static_cast<std::size_t>(end - begin));
  if (text.find('\0') != std::string_view::npos) {
    throw ParseError(where(name, 1) + "NUL byte in the file; this is not a text CSV file");
  }
  if (const auto cr = text.find('\r'); cr != std::string_view::npos && text.find('\n') == std::string_view::npos &&
                                       cr + 1 < text.size()) {
    throw ParseError(where(name, 1) + "lines end in a carriage return (CR) alone, without a line feed "
                                      "(classic Mac line endings); save the file with LF or CRLF line endings");
  }
  GloveInputs out;
  out.source = name;
  std::vector<std::string_view> cells;
  std::array<int, kGloveInputs> input_col{-1, -1, -1, -1};
  int time_col = -1;
  std::size_t n_cols = 0;
  std::vector<std::array<double, kGloveInputs>> rows;
  long line = 0;
  bool header_seen = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view raw = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line;
    if (trim(raw).empty()) {
      if (!header_seen) throw ParseError(where(name, line) + "blank line before the header");
      continue;  // trailing blank lines are common in hand-edited files
    }
    split_cells(raw, cells);
    if (!header_seen) {
      header_seen = true;
      n_cols = cells.size();
      for (std::size_t c = 0; c < cells.size(); ++c) {
        for (int i = 0; i < kGloveInputs; ++i) {
          if (cells[c] == kInputColumns[static_cast<std::size_t>(i)]) {
            if (input_col[static_cast<std::size_t>(i)] >= 0) {
              throw ParseError(where(name, line) + "column '" + std::string(cells[c]) + "': duplicate column");
            }
            input_col[static_cast<std::size_t>(i)] = static_cast<int>(c);
          }
        }
        if (cells[c] == "TimeStamp") time_col = static_cast<int>(c);
      }
      for (int i = 0; i < kGloveInputs; ++i) {
        if (input_col[static_cast<std::size_t>(i)] < 0) {
          throw ParseError(where(name, line) + "column '" + kInputColumns[static_cast<std::size_t>(i)] +
                           "': missing; the model needs ThumbClosure, IndexClosure, MiddleClosure, "
                           "ThumbAbduction");
        }
      }
      continue;
    }
    if (cells.size() != n_cols) {
      throw ParseError(where(name, line) + "expected " + std::to_string(n_cols) + " cells as in the header, got " +
                       std::to_string(cells.size()));
    }
    std::array<double, kGloveInputs> r{};
    for (int i = 0; i < kGloveInputs; ++i) {
      const auto c = static_cast<std::size_t>(input_col[static_cast<std::size_t>(i)]);
      r[static_cast<std::size_t>(i)] = parse_number(cells[c], name, line, kInputColumns[static_cast<std::size_t>(i)]);
    }
    if (time_col >= 0) {
      const double t = parse_number(cells[static_cast<std::size_t>(time_col)], name, line, "TimeStamp");
      const bool first = out.timestamps.empty();
      const std::string bad = time_stamp_problem(t, first, first ? 0.0 : out.timestamps.back(),
                                                 first ? 0 : out.lines.back());
      if (!bad.empty()) throw ParseError(where(name, line) + bad);
      out.timestamps.push_back(t);
    }
    rows.push_back(r);
    out.lines.push_back(line);
  }
  if (!header_seen) throw ParseError(where(name, 1) + "empty file; expected a header line");
  if (rows.empty()) throw ParseError(where(name, 1) + "header only: no data rows follow");
  out.inputs.resize(static_cast<Eigen::Index>(rows.size()), kGloveInputs);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int i = 0; i < kGloveInputs; ++i) out.inputs(static_cast<Eigen::Index>(r), i) = rows[r][static_cast<std::size_t>(i)];
  }
  return out;
}

GloveInputs read_glove_inputs(const std::string& path) {
  const std::string bytes = read_file(path, kCsvReadLimit);
  return parse_glove_inputs(path, bytes.data(), bytes.data() + bytes.size());
}

}  // namespace handretarget
