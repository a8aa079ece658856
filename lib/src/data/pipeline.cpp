#include "handretarget/data/pipeline.h"

#include <numeric>

#include "handretarget/core/errors.h"
#include "handretarget/data/filter.h"

namespace handretarget {

namespace {

std::vector<long> all_rows(const Dataset& d) {
  std::vector<long> rows(static_cast<std::size_t>(d.size()));
  std::iota(rows.begin(), rows.end(), 0L);
  return rows;
}

long dropped(std::size_t before, std::size_t after) { return static_cast<long>(before - after); }

}  // namespace

PreparedRows prepare_rows(const std::vector<Recording>& recordings, const std::vector<Recording>& test_recordings,
                          const RowPlan& plan) {
  const bool by_file = !test_recordings.empty();
  if (plan.split && (plan.split->mode == SplitMode::kFiles) != by_file) {
    throw ConfigError(by_file ? "prepare_rows: test recordings were given, so the split mode must be 'files'"
                              : "prepare_rows: split mode 'files' needs test recordings");
  }
  if (!plan.split && by_file) {
    throw ConfigError("prepare_rows: test recordings were given to a plan without a split (an evaluation)");
  }
  const RowFilter& f = plan.filter;
  const bool per_recording = f.enabled && f.statistics == FilterStatistics::kPerRecording;
  const bool training_rows = f.enabled && f.statistics == FilterStatistics::kTrainingRows;

  PreparedRows p;
  const Dataset all = make_windows(recordings, plan.context);
  std::vector<long> rows = all_rows(all);
  p.windows = all.size();
  long dropped_before_split = 0;
  if (per_recording) {
    const FilterReport report = zscore_filter(recordings, f.threshold);
    rows = kept_indices(all, report);
    dropped_before_split = report.rows - report.kept;
  }
  if (!plan.split) {
    p.dropped_test = dropped_before_split;
    p.test = subset(all, rows);
    return p;
  }
  p.dropped_train = dropped_before_split;
  Dataset test_set = by_file ? make_windows(test_recordings, plan.context) : Dataset{};
  Split split = split_rows(all, rows, *plan.split);
  p.test_windows = test_set.size();
  p.split_train = static_cast<long>(split.train.size());
  p.split_val = static_cast<long>(split.val.size());
  p.split_test = by_file ? p.test_windows : static_cast<long>(split.test.size());
  if (training_rows) {
    const ZScoreStats stats = zscore_stats(all, split.train);
    const std::size_t before = split.train.size() + split.val.size();
    split.train = zscore_keep_rows(all, split.train, stats, f.threshold);
    split.val = zscore_keep_rows(all, split.val, stats, f.threshold);
    p.dropped_train = dropped(before, split.train.size() + split.val.size());
    if (f.test_rows) {
      if (by_file) {
        const std::vector<long> kept = zscore_keep_rows(test_set, all_rows(test_set), stats, f.threshold);
        p.dropped_test = dropped(static_cast<std::size_t>(test_set.size()), kept.size());
        test_set = subset(test_set, kept);
      } else {
        const std::size_t before_test = split.test.size();
        split.test = zscore_keep_rows(all, split.test, stats, f.threshold);
        p.dropped_test = dropped(before_test, split.test.size());
      }
    }
  }
  p.train = subset(all, split.train);
  p.val = subset(all, split.val);
  p.test = by_file ? std::move(test_set) : subset(all, split.test);
  return p;
}

}  // namespace handretarget
