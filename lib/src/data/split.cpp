#include "handretarget/data/split.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"
#include "handretarget/core/quote.h"

namespace handretarget {

namespace {

void check_options(const SplitOptions& o) {
  const auto in_unit = [](double f, bool zero_ok) { return std::isfinite(f) && f < 1.0 && (zero_ok ? f >= 0.0 : f > 0.0); };
  if (o.mode != SplitMode::kFiles && !in_unit(o.test_fraction, false)) {
    throw ConfigError("split: test_fraction must be in (0, 1), got " + std::to_string(o.test_fraction));
  }
  if (!in_unit(o.val_fraction, true)) {
    throw ConfigError("split: validation_fraction must be in [0, 1), got " + std::to_string(o.val_fraction));
  }
  if (o.mode == SplitMode::kBlocks && o.block_rows < 1) {
    throw ConfigError("split: block_rows must be at least 1, got " + std::to_string(o.block_rows));
  }
  if (o.mode == SplitMode::kBlocks && o.val_fraction != 0.0) {
    throw ConfigError("split: the time-block split has no validation part (validation_fraction must be 0)");
  }
}

std::size_t rounded(std::size_t n, double fraction) {
  return static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
}

// The first round(n * fraction) of v after a shuffle, sorted; v keeps the rest, in drawn order.
std::vector<long> draw(std::vector<long>& v, double fraction, Rng& rng) {
  shuffle(v, rng);
  const auto n = static_cast<std::ptrdiff_t>(rounded(v.size(), fraction));
  std::vector<long> drawn(v.begin(), v.begin() + n);
  v.erase(v.begin(), v.begin() + n);
  std::sort(drawn.begin(), drawn.end());
  return drawn;
}

// Position of a row in its recording's time, in [0, 1): row_in_file / recording length.
class TimePosition {
 public:
  explicit TimePosition(const Dataset& data) : data_(data) {
    for (long i = 0; i < data.size(); ++i) {
      const auto f = static_cast<std::size_t>(data.file_index[i]);
      if (f >= length_.size()) length_.resize(f + 1, 0);
      length_[f] = std::max(length_[f], data.row_in_file[i] + 1);
    }
  }
  double operator()(long i) const {
    return double(data_.row_in_file[i]) / double(length_[static_cast<std::size_t>(data_.file_index[i])]);
  }

 private:
  const Dataset& data_;
  std::vector<long> length_;
};

}  // namespace

Split split_rows(const Dataset& data, const std::vector<long>& rows, const SplitOptions& o) {
  check_options(o);
  for (long i : rows) {
    if (i < 0 || i >= data.size()) {
      throw ShapeError("split_rows: row " + std::to_string(i) + " is outside [0, " + std::to_string(data.size()) + ")");
    }
  }
  Rng rng(o.seed);
  const TimePosition position(data);
  Split s;
  if (o.mode == SplitMode::kRandom) {
    s.train = rows;
    s.test = draw(s.train, o.test_fraction, rng);
  } else if (o.mode == SplitMode::kTime) {
    for (long i : rows) (position(i) >= 1.0 - o.test_fraction ? s.test : s.train).push_back(i);
  } else if (o.mode == SplitMode::kBlocks) {
    for (long i : rows) {
      const double b = static_cast<double>(data.row_in_file[i] / o.block_rows);
      (std::floor((b + 1.0) * o.test_fraction) > std::floor(b * o.test_fraction) ? s.test : s.train).push_back(i);
    }
  } else {
    s.train = rows;
  }
  if (o.val_fraction == 0.0) return s;
  if (o.mode == SplitMode::kTime) {
    const double train_end = 1.0 - o.test_fraction;
    std::vector<long> rest;
    for (long i : s.train) (position(i) >= train_end - o.val_fraction * train_end ? s.val : rest).push_back(i);
    s.train = std::move(rest);
  } else {
    s.val = draw(s.train, o.val_fraction, rng);
  }
  std::sort(s.train.begin(), s.train.end());
  return s;
}

Split split_by_file(const Dataset& data, const std::vector<int>& val_files, const std::vector<int>& test_files) {
  for (int f : val_files) {
    if (std::find(test_files.begin(), test_files.end(), f) != test_files.end()) {
      throw ConfigError("split_by_file: file " + std::to_string(f) + " is in both the validation and the test files");
    }
  }
  Split s;
  for (long i = 0; i < data.size(); ++i) {
    const int f = data.file_index[i];
    if (std::find(test_files.begin(), test_files.end(), f) != test_files.end()) {
      s.test.push_back(i);
    } else if (std::find(val_files.begin(), val_files.end(), f) != val_files.end()) {
      s.val.push_back(i);
    } else {
      s.train.push_back(i);
    }
  }
  return s;
}

std::vector<int> file_indices(const std::vector<Recording>& recordings, const std::vector<std::string>& names) {
  std::vector<int> out;
  for (const std::string& name : names) {
    int found = -1;
    for (std::size_t f = 0; f < recordings.size(); ++f) {
      const std::string& src = recordings[f].source;
      if (src == name || std::filesystem::path(src).filename() == name) {
        if (found >= 0) {
          throw ConfigError("file_indices: " + quote_excerpt(name) + " matches both " + recordings[found].source +
                            " and " + src + "; give the full path");
        }
        found = static_cast<int>(f);
      }
    }
    if (found < 0) throw ConfigError("file_indices: no loaded recording is named " + quote_excerpt(name));
    out.push_back(found);
  }
  return out;
}

}  // namespace handretarget
