#include "handretarget/data/split.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"

namespace handretarget {

namespace {

void check_fractions(const char* what, double val_fraction, double test_fraction) {
  const auto bad = [](double f) { return !std::isfinite(f) || f < 0.0 || f >= 1.0; };
  if (bad(val_fraction) || bad(test_fraction) || val_fraction + test_fraction >= 1.0) {
    throw ConfigError(std::string(what) + ": val_fraction " + std::to_string(val_fraction) +
                      " and test_fraction " + std::to_string(test_fraction) +
                      " must each be in [0, 1) and sum to less than 1");
  }
}

long rounded(long n, double fraction) { return std::lround(static_cast<double>(n) * fraction); }

void shuffle(std::vector<long>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(rng.below(i));
    std::swap(v[i - 1], v[j]);
  }
}

void sort_all(Split& s) {
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.val.begin(), s.val.end());
  std::sort(s.test.begin(), s.test.end());
}

}  // namespace

Split random_split(long n, double val_fraction, double test_fraction, std::uint64_t seed) {
  check_fractions("random_split", val_fraction, test_fraction);
  if (n < 0) throw ConfigError("random_split: n is " + std::to_string(n));
  std::vector<long> order(n);
  std::iota(order.begin(), order.end(), 0L);
  Rng rng(seed);
  shuffle(order, rng);
  const long n_test = rounded(n, test_fraction);
  const long n_val = rounded(n, val_fraction);
  Split s;
  s.test.assign(order.begin(), order.begin() + n_test);
  s.val.assign(order.begin() + n_test, order.begin() + n_test + n_val);
  s.train.assign(order.begin() + n_test + n_val, order.end());
  sort_all(s);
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
          throw ConfigError("file_indices: '" + name + "' matches both " + recordings[found].source +
                            " and " + src + "; give the full path");
        }
        found = static_cast<int>(f);
      }
    }
    if (found < 0) throw ConfigError("file_indices: no loaded recording is named '" + name + "'");
    out.push_back(found);
  }
  return out;
}

Split split_time_blocks(const Dataset& data, double test_fraction, double val_fraction, long gap) {
  check_fractions("split_time_blocks", val_fraction, test_fraction);
  if (gap < 0) throw ConfigError("split_time_blocks: gap must be >= 0, got " + std::to_string(gap));
  // Rows grouped by file, in time order; make_windows already produces that, subsets may not.
  std::vector<long> order(data.size());
  std::iota(order.begin(), order.end(), 0L);
  std::stable_sort(order.begin(), order.end(), [&](long a, long b) {
    return data.file_index[a] != data.file_index[b] ? data.file_index[a] < data.file_index[b]
                                                    : data.row_in_file[a] < data.row_in_file[b];
  });
  Split s;
  for (std::size_t begin = 0; begin < order.size();) {
    std::size_t end = begin;
    while (end < order.size() && data.file_index[order[end]] == data.file_index[order[begin]]) ++end;
    const long n = static_cast<long>(end - begin);
    const long n_test = rounded(n, test_fraction);
    const long n_val = rounded(n, val_fraction);
    long test_start = n - n_test;
    long val_start = test_start - (n_test > 0 ? gap : 0) - n_val;
    long train_end = val_start - (n_val > 0 ? gap : 0);
    for (long k = 0; k < n; ++k) {
      const long i = order[begin + k];
      if (k >= test_start) {
        s.test.push_back(i);
      } else if (n_val > 0 && k >= val_start && k < val_start + n_val) {
        s.val.push_back(i);
      } else if (k < train_end) {
        s.train.push_back(i);
      }
    }
    begin = end;
  }
  sort_all(s);
  return s;
}

Split carve_validation(const std::vector<long>& train, double val_fraction, std::uint64_t seed) {
  check_fractions("carve_validation", val_fraction, 0.0);
  std::vector<long> order = train;
  Rng rng(seed);
  shuffle(order, rng);
  const long n_val = rounded(static_cast<long>(order.size()), val_fraction);
  Split s;
  s.val.assign(order.begin(), order.begin() + n_val);
  s.train.assign(order.begin() + n_val, order.end());
  sort_all(s);
  return s;
}

}  // namespace handretarget
