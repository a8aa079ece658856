// Train / validation / test splits of a Dataset's rows, as lists of row indices. The row
// pipeline (pipeline.h) splits with split_rows and nothing else: the trainer's split, and
// fine-tuning's validation tail (the kTime test block), are this function.
//
// All randomness comes from Rng(seed), so a split is the same on every platform. Counts are
// rounded to nearest. ConfigError for fractions outside their ranges and for unknown or doubly
// assigned files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "handretarget/core/json_reader.h"
#include "handretarget/core/random.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/dataset.h"

namespace handretarget {

struct Split {
  std::vector<long> train;
  std::vector<long> val;
  std::vector<long> test;
};

enum class SplitMode {
  kRandom,  // a seeded random part of the rows is the test set
  kTime,    // the last part of every recording (in time) is the test block
  kFiles,   // the test set is other recordings: every row given trains (or validates)
  // Fine-tuning's validation (train/finetune.h), not a config split mode: every recording cut
  // into time blocks of block_rows rows, and blocks spread evenly over it are the test rows.
  kBlocks,
};
inline constexpr EnumName<SplitMode> kSplitModeNames[] = {
    {SplitMode::kRandom, "random"}, {SplitMode::kTime, "time"}, {SplitMode::kFiles, "files"}};

struct SplitOptions {
  SplitMode mode = SplitMode::kRandom;
  double test_fraction = 0.2;  // (0, 1); kRandom and kTime
  double val_fraction = 0.1;   // [0, 1) of the training part; 0: no validation part
  std::uint64_t seed = 42;
  long block_rows = 40;        // kBlocks: rows per time block (2 s at 20 Hz)
};

// Splits `rows` (indices into data, ascending, e.g. the rows an outlier filter kept):
//   test   kRandom: the first round(n * test_fraction) of the rows after a shuffle with
//          Rng(seed); kTime: the rows whose position row_in_file / L is >= 1 - test_fraction,
//          L the recording's length in data (the largest row_in_file + 1): the last
//          floor(L * test_fraction) rows (1001 rows at 0.2: rows 801-1000), compared in double,
//          so where L * test_fraction is within rounding of a whole number the boundary can sit
//          one row either way; kFiles: none; kBlocks: the rows of block b = row_in_file /
//          block_rows of each recording where floor((b + 1) f) > floor(b f), f the test_fraction:
//          one block in every 1/f (at 0.2 blocks 4, 9, 14, ...: the last of every five), so the
//          test rows sample the whole recording in time. kBlocks has no validation part.
//   val    kTime: the block just before each test block, positions >= (1 - t)(1 - v), so the
//          validation rows are as much "future" as the test rows; otherwise the first
//          round(n_train * val_fraction) training rows after a second shuffle with the same
//          generator (continuing after the test draw).
//   train  the rest.
// test and val are sorted, and train too when a validation part is carved. Without one, kRandom's
// train keeps the order of the draw: training visits rows in that order, so sorting it would
// change every such run's result (the published protocol's among them).
Split split_rows(const Dataset& data, const std::vector<long>& rows, const SplitOptions& options);

// Whole recordings: rows of files in val_files go to val, test_files to test, all others train.
Split split_by_file(const Dataset& data, const std::vector<int>& val_files, const std::vector<int>& test_files);
// Positions of the named recordings, matched on Recording::source or its file name.
std::vector<int> file_indices(const std::vector<Recording>& recordings, const std::vector<std::string>& names);

}  // namespace handretarget
