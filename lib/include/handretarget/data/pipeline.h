// The rows a training run, an evaluation and a fine-tuning run work on, composed in one place:
// windows of the recordings (dataset.h), the outlier filter (filter.h) and the split (split.h),
// in the order a RowPlan gives. The trainer, `eval` and `finetune` all call prepare_rows; none
// of them composes these steps itself.
//
//   1. windows at plan.context of every recording (and of every test recording), so a sample's
//      history is its real neighbouring frames whatever the filter drops later;
//   2. with FilterStatistics::kPerRecording, each recording's rows judged by that recording's
//      own statistics, before any split (the published code's order);
//   3. the split (split_rows), or none: every row is an evaluation row (PreparedRows::test);
//   4. with FilterStatistics::kTrainingRows, the training part's statistics judge the training
//      and validation rows, and the test rows when RowFilter::test_rows.
#pragma once

#include <optional>
#include <vector>

#include "handretarget/data/csv.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/split.h"

namespace handretarget {

// Where the z-score filter's statistics come from.
enum class FilterStatistics {
  kPerRecording,  // each recording's own rows, before the split (the test recordings are not filtered)
  kTrainingRows,  // the training part's rows, after the split
};

struct RowFilter {
  bool enabled = false;
  double threshold = 2.5;  // |z| >= threshold drops a row (data/filter.h)
  FilterStatistics statistics = FilterStatistics::kTrainingRows;
  bool test_rows = false;  // kTrainingRows: judge the test rows (split's or test recordings') too
};

struct RowPlan {
  int context = 1;
  // How the recordings' rows divide into training, validation and test rows (split_rows). With
  // test recordings the mode must be kFiles, and they are the test rows. None: every row of the
  // recordings is a test row (an evaluation); test recordings are then refused.
  std::optional<SplitOptions> split;
  RowFilter filter;
};

struct PreparedRows {
  Dataset train, val, test;  // in split_rows' order (test recordings' rows in file order)
  long dropped_train = 0;    // rows the filter dropped from the training and validation parts
  long dropped_test = 0;     // rows the filter dropped from the test part
  // What each step left, for messages that say which step removed the rows: the windows of the
  // recordings and of the test recordings, and the split's parts before a kTrainingRows filter.
  long windows = 0, test_windows = 0;
  long split_train = 0, split_val = 0, split_test = 0;
};

// recordings: the rows to split (or, without a split, to evaluate); test_recordings: a by-file
// test set, or empty. ConfigError for a split mode that does not match the test recordings
// given, and for the errors of the steps (context < 1, fractions, threshold).
PreparedRows prepare_rows(const std::vector<Recording>& recordings, const std::vector<Recording>& test_recordings,
                          const RowPlan& plan);

}  // namespace handretarget
