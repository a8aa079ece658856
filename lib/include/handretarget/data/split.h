// Train / validation / test splits of a Dataset, as lists of row indices (each list sorted).
//
// Fractions are of rows; counts are rounded to nearest. All randomness comes from Rng(seed), so
// a split is the same on every platform. ConfigError for fractions outside [0, 1) or summing to
// 1 or more, and for unknown or doubly assigned files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "handretarget/data/csv.h"
#include "handretarget/data/dataset.h"

namespace handretarget {

struct Split {
  std::vector<long> train;
  std::vector<long> val;
  std::vector<long> test;
};

// Shuffles 0..n-1 (Fisher-Yates with Rng(seed)); the first round(n*test_fraction) are test, the
// next round(n*val_fraction) validation, the rest train. Rows of one recording land in all three,
// so neighbouring near-identical frames leak across: an optimistic estimate (the published one).
Split random_split(long n, double val_fraction, double test_fraction, std::uint64_t seed);

// Whole recordings: rows of files in val_files go to val, test_files to test, all others train.
Split split_by_file(const Dataset& data, const std::vector<int>& val_files, const std::vector<int>& test_files);
// Positions of the named recordings, matched on Recording::source or its file name.
std::vector<int> file_indices(const std::vector<Recording>& recordings, const std::vector<std::string>& names);

// Per recording, in time order (row_in_file): the last round(n_f*test_fraction) rows are test,
// the round(n_f*val_fraction) rows before them validation, the rest train. `gap` rows are dropped
// before each held-out block (set it to context-1 so no test window sees a training frame).
Split split_time_blocks(const Dataset& data, double test_fraction, double val_fraction = 0.0, long gap = 0);

// Moves a seeded random round(n*val_fraction) of `train` into val; test stays empty.
Split carve_validation(const std::vector<long>& train, double val_fraction, std::uint64_t seed);

}  // namespace handretarget
