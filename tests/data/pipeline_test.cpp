// prepare_rows, the one composition of windows, outlier filter and split that training, `eval`
// and `finetune` use: each plan's rows worked by hand, the filter's statistics per plan, the
// time split's boundary rows, and the plans it refuses.
#include <catch2/catch.hpp>

#include <numeric>

#include "data/data_test_util.h"
#include "handretarget/core/errors.h"
#include "handretarget/data/pipeline.h"

using namespace handretarget;
using handretarget::test::ramp;

namespace {

// A ramp recording (data_test_util.h) whose second angle is 0 except 1000 at the given rows:
// z-score outliers by any statistics that include enough zero rows.
Recording spiked(int id, long rows, std::vector<long> spikes) {
  Recording r = ramp(id, rows);
  for (long s : spikes) r.angles(s, 1) = 1000.0;
  return r;
}

// The rows of a prepared part as (file, row in file) pairs.
std::vector<std::pair<int, long>> where(const Dataset& d) {
  std::vector<std::pair<int, long>> out;
  for (long i = 0; i < d.size(); ++i) out.emplace_back(d.file_index[i], d.row_in_file[i]);
  return out;
}

std::vector<std::pair<int, long>> rows_of(int file, std::vector<long> rows) {
  std::vector<std::pair<int, long>> out;
  for (long r : rows) out.emplace_back(file, r);
  return out;
}

std::vector<long> range_without(long begin, long end, std::vector<long> skip) {
  std::vector<long> v;
  for (long i = begin; i < end; ++i) {
    if (std::find(skip.begin(), skip.end(), i) == skip.end()) v.push_back(i);
  }
  return v;
}

RowPlan time_plan(double test_fraction, FilterStatistics statistics, bool filter, bool test_rows) {
  RowPlan plan;
  plan.split = SplitOptions{.mode = SplitMode::kTime, .test_fraction = test_fraction, .val_fraction = 0.0};
  plan.filter = {.enabled = filter, .threshold = 2.5, .statistics = statistics, .test_rows = test_rows};
  return plan;
}

}  // namespace

TEST_CASE("pipeline: time split with the training rows' statistics, worked by hand", "[data][pipeline]") {
  // 20 rows; spikes at row 3 (a training row) and row 18 (in the last 20%: rows 16-19). The
  // training rows 0-15 have mean 62.5 and sd 242 in that column: each spike has |z| 3.9.
  const std::vector<Recording> recs = {spiked(0, 20, {3, 18})};
  const PreparedRows judged = prepare_rows(recs, {}, time_plan(0.2, FilterStatistics::kTrainingRows, true, true));
  CHECK(where(judged.train) == rows_of(0, range_without(0, 16, {3})));
  CHECK(where(judged.test) == rows_of(0, {16, 17, 19}));
  CHECK(judged.val.size() == 0);
  CHECK(judged.dropped_train == 1);
  CHECK(judged.dropped_test == 1);
  // The windows hold the recording's own rows: inputs of row r start with r.
  CHECK(judged.test.inputs(2, 0) == 19.0);

  // test_rows off: the test block keeps its outlier.
  const PreparedRows kept = prepare_rows(recs, {}, time_plan(0.2, FilterStatistics::kTrainingRows, true, false));
  CHECK(where(kept.train) == where(judged.train));
  CHECK(where(kept.test) == rows_of(0, {16, 17, 18, 19}));
  CHECK(kept.dropped_test == 0);

  // Filter off: every row.
  const PreparedRows all = prepare_rows(recs, {}, time_plan(0.2, FilterStatistics::kTrainingRows, false, true));
  CHECK(where(all.train) == rows_of(0, range_without(0, 16, {})));
  CHECK(where(all.test) == rows_of(0, {16, 17, 18, 19}));
  CHECK(all.dropped_train + all.dropped_test == 0);
}

TEST_CASE("pipeline: per-recording statistics filter before the split", "[data][pipeline]") {
  // All 20 rows: mean 100, sd 300, each spike |z| 3: both go before the split, counted as
  // training rows dropped (the published code filtered its files first).
  const std::vector<Recording> recs = {spiked(0, 20, {3, 18})};
  const PreparedRows p = prepare_rows(recs, {}, time_plan(0.2, FilterStatistics::kPerRecording, true, true));
  CHECK(where(p.train) == rows_of(0, range_without(0, 16, {3})));
  // Positions stay those of the whole recording: row 18 gone, the block is still rows 16-19.
  CHECK(where(p.test) == rows_of(0, {16, 17, 19}));
  CHECK(p.dropped_train == 2);
  CHECK(p.dropped_test == 0);
}

TEST_CASE("pipeline: an evaluation is every row, filtered per recording", "[data][pipeline]") {
  const std::vector<Recording> recs = {spiked(0, 20, {3, 18}), spiked(1, 10, {})};
  RowPlan plan;
  plan.context = 3;
  const PreparedRows every = prepare_rows(recs, {}, plan);
  CHECK(every.test.size() == 30);
  CHECK(every.train.size() + every.val.size() == 0);
  CHECK(every.test.inputs.cols() == 12);
  plan.filter = {.enabled = true, .threshold = 2.5, .statistics = FilterStatistics::kPerRecording};
  const PreparedRows filtered = prepare_rows(recs, {}, plan);
  std::vector<std::pair<int, long>> expected = rows_of(0, range_without(0, 20, {3, 18}));
  for (const auto& r : rows_of(1, range_without(0, 10, {}))) expected.push_back(r);
  CHECK(where(filtered.test) == expected);
  CHECK(filtered.dropped_test == 2);
  // The windows were cut before the filter: row 4's history is rows 2, 3, 4 (row 3 dropped as
  // a target, not as a frame).
  CHECK(filtered.test.inputs(3, 0) == 2.0);
  CHECK(filtered.test.inputs(3, 4) == 3.0);
}

TEST_CASE("pipeline: test recordings are the test rows, judged by the training statistics", "[data][pipeline]") {
  const std::vector<Recording> train = {spiked(0, 20, {3, 18})};
  // The same angle ranges as the training file (ramp 0), another recording.
  const std::vector<Recording> test = {spiked(0, 10, {5})};
  RowPlan plan;
  plan.split = SplitOptions{.mode = SplitMode::kFiles, .val_fraction = 0.0};
  plan.filter = {.enabled = true, .threshold = 2.5, .statistics = FilterStatistics::kTrainingRows, .test_rows = true};
  // The training rows are all 20 (mean 100, sd 300): the spikes have |z| 3 in both files.
  const PreparedRows p = prepare_rows(train, test, plan);
  CHECK(where(p.train) == rows_of(0, range_without(0, 20, {3, 18})));
  CHECK(where(p.test) == rows_of(0, range_without(0, 10, {5})));  // file 0 of the test recordings
  CHECK(p.dropped_train == 2);
  CHECK(p.dropped_test == 1);
  // Per-recording statistics never judge the test recordings.
  plan.filter.statistics = FilterStatistics::kPerRecording;
  const PreparedRows q = prepare_rows(train, test, plan);
  CHECK(q.test.size() == 10);
  CHECK(q.dropped_test == 0);
}

TEST_CASE("pipeline: the time split's boundary rows", "[data][pipeline][split]") {
  // The tail is the rows with r / L >= 1 - f: the last floor(f L) rows (split.h). 10 rows at 0.25: rows
  // 8 and 9 (2.5 rounds down); 1001 rows at 0.2: rows 801-1000 (200.2 rounds down).
  const RowPlan quarter = time_plan(0.25, FilterStatistics::kTrainingRows, false, false);
  const PreparedRows ten = prepare_rows({ramp(0, 10)}, {}, quarter);
  CHECK(where(ten.test) == rows_of(0, {8, 9}));
  CHECK(where(ten.train).back() == std::pair<int, long>{0, 7});
  const PreparedRows big = prepare_rows({ramp(0, 1001)}, {}, time_plan(0.2, FilterStatistics::kTrainingRows, false, false));
  CHECK(big.test.size() == 200);
  CHECK(big.test.row_in_file.front() == 801);
  CHECK(big.train.row_in_file.back() == 800);
  // Exactly a whole number of rows: 1000 at 0.2 is rows 800-999.
  const PreparedRows even = prepare_rows({ramp(0, 1000)}, {}, time_plan(0.2, FilterStatistics::kTrainingRows, false, false));
  CHECK(even.test.size() == 200);
  CHECK(even.test.row_in_file.front() == 800);
}

TEST_CASE("pipeline: plans that do not match the recordings are refused", "[data][pipeline]") {
  const std::vector<Recording> recs = {ramp(0, 10)};
  RowPlan files;
  files.split = SplitOptions{.mode = SplitMode::kFiles};
  CHECK_THROWS_WITH(prepare_rows(recs, {}, files), Catch::Contains("needs test recordings"));
  RowPlan random;
  random.split = SplitOptions{.mode = SplitMode::kRandom};
  CHECK_THROWS_WITH(prepare_rows(recs, recs, random), Catch::Contains("must be 'files'"));
  CHECK_THROWS_WITH(prepare_rows(recs, recs, RowPlan{}), Catch::Contains("without a split"));
  RowPlan zero_context;
  zero_context.context = 0;
  CHECK_THROWS_AS(prepare_rows(recs, {}, zero_context), ConfigError);
}
