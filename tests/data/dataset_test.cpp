#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include "handretarget/core/errors.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/split.h"

using namespace handretarget;

namespace {

// Frame t of recording `id` has inputs (100*id + t, 0.1, 0.2, 0.3) and angle (1000*id + t).
Recording ramp(int id, long rows) {
  Recording r;
  r.source = "dir/file" + std::to_string(id) + ".csv";
  r.layout = HandLayout::from_letters("T");
  r.inputs = Eigen::MatrixXd::Zero(rows, 4);
  r.angles = Eigen::MatrixXd::Zero(rows, 9);
  for (long t = 0; t < rows; ++t) {
    r.inputs.row(t) << 100.0 * id + t, 0.1, 0.2, 0.3;
    r.angles(t, 0) = 1000.0 * id + t;
  }
  return r;
}

}  // namespace

TEST_CASE("windows: oldest first, first frame repeated as padding, never across files", "[data][windows]") {
  const std::vector<Recording> recs = {ramp(0, 4), ramp(1, 2)};
  const Dataset d = make_windows(recs, 3);
  REQUIRE(d.size() == 6);
  CHECK(d.inputs.cols() == 12);
  CHECK(d.context == 3);
  const auto frame = [&](long row, int slot) { return d.inputs(row, slot * 4); };
  // Recording 0: t=0 -> [0,0,0], t=1 -> [0,0,1], t=2 -> [0,1,2], t=3 -> [1,2,3].
  CHECK((frame(0, 0) == 0 && frame(0, 1) == 0 && frame(0, 2) == 0));
  CHECK((frame(1, 0) == 0 && frame(1, 1) == 0 && frame(1, 2) == 1));
  CHECK((frame(2, 0) == 0 && frame(2, 1) == 1 && frame(2, 2) == 2));
  CHECK((frame(3, 0) == 1 && frame(3, 1) == 2 && frame(3, 2) == 3));
  // Recording 1 starts fresh: padded with its own first frame, not recording 0's last.
  CHECK((frame(4, 0) == 100 && frame(4, 1) == 100 && frame(4, 2) == 100));
  CHECK((frame(5, 0) == 100 && frame(5, 1) == 100 && frame(5, 2) == 101));
  CHECK(d.inputs(5, 11) == 0.3);
  CHECK(d.angles(3, 0) == 3.0);
  CHECK(d.angles(5, 0) == 1001.0);
  CHECK(d.file_index == std::vector<int>{0, 0, 0, 0, 1, 1});
  CHECK(d.row_in_file == std::vector<long>{0, 1, 2, 3, 0, 1});

  const Dataset one = make_windows(recs, 1);
  CHECK(one.inputs.topRows(4) == recs[0].inputs);
  CHECK_THROWS_AS(make_windows(recs, 0), ConfigError);

  std::vector<Recording> mixed = recs;
  mixed[1].angles = Eigen::MatrixXd::Zero(2, 18);
  CHECK_THROWS_AS(make_windows(mixed, 2), ShapeError);
}

TEST_CASE("windows: subset keeps rows and their provenance", "[data][windows]") {
  const Dataset d = make_windows({ramp(0, 4), ramp(1, 2)}, 2);
  const Dataset s = subset(d, {5, 0, 5});
  CHECK(s.size() == 3);
  CHECK(s.inputs.row(0) == d.inputs.row(5));
  CHECK(s.angles.row(1) == d.angles.row(0));
  CHECK(s.file_index == std::vector<int>{1, 0, 1});
  CHECK(s.row_in_file == std::vector<long>{1, 0, 1});
  CHECK(s.context == 2);
  CHECK_THROWS_AS(subset(d, {6}), ShapeError);
}

TEST_CASE("split: seeded random split is a deterministic partition", "[data][split]") {
  const Split a = random_split(1000, 0.1, 0.2, 42);
  const Split b = random_split(1000, 0.1, 0.2, 42);
  const Split c = random_split(1000, 0.1, 0.2, 43);
  CHECK(a.train == b.train);
  CHECK(a.val == b.val);
  CHECK(a.test == b.test);
  CHECK(a.test != c.test);
  CHECK(a.test.size() == 200);
  CHECK(a.val.size() == 100);
  CHECK(a.train.size() == 700);
  std::set<long> all(a.train.begin(), a.train.end());
  all.insert(a.val.begin(), a.val.end());
  all.insert(a.test.begin(), a.test.end());
  CHECK(all.size() == 1000);
  CHECK(std::is_sorted(a.train.begin(), a.train.end()));
  CHECK_THROWS_AS(random_split(10, 0.5, 0.5, 1), ConfigError);
  CHECK_THROWS_AS(random_split(10, -0.1, 0.2, 1), ConfigError);
}

TEST_CASE("split: by file and by name", "[data][split]") {
  const std::vector<Recording> recs = {ramp(0, 3), ramp(1, 2), ramp(2, 4)};
  const Dataset d = make_windows(recs, 1);
  const Split s = split_by_file(d, file_indices(recs, {"file1.csv"}), file_indices(recs, {"dir/file2.csv"}));
  CHECK(s.train == std::vector<long>{0, 1, 2});
  CHECK(s.val == std::vector<long>{3, 4});
  CHECK(s.test == std::vector<long>{5, 6, 7, 8});
  CHECK_THROWS_WITH(file_indices(recs, {"file9.csv"}), Catch::Contains("file9.csv"));
  CHECK_THROWS_AS(split_by_file(d, {1}, {1}), ConfigError);
}

TEST_CASE("split: contiguous time blocks per recording", "[data][split]") {
  const std::vector<Recording> recs = {ramp(0, 10), ramp(1, 20)};
  const Dataset d = make_windows(recs, 1);
  const Split s = split_time_blocks(d, 0.2, 0.1);
  // File 0 (rows 0-9): test 8-9, val 7, train 0-6. File 1 (rows 10-29): test 26-29, val 24-25.
  CHECK(s.test == std::vector<long>{8, 9, 26, 27, 28, 29});
  CHECK(s.val == std::vector<long>{7, 24, 25});
  CHECK(s.train.size() == 7 + 14);
  CHECK(s.train.back() == 23);

  const Split g = split_time_blocks(d, 0.2, 0.1, 1);  // one row dropped before each held-out block
  CHECK(g.test == s.test);
  CHECK(g.val == std::vector<long>{6, 23, 24});
  CHECK(g.train.back() == 21);
  CHECK(g.train.size() == 5 + 12);

  const Split shuffled = split_time_blocks(subset(d, {29, 3, 0, 28}), 0.5);
  CHECK(shuffled.test == std::vector<long>{0, 1});  // the later row of each file
}

TEST_CASE("split: carving a seeded validation set out of training rows", "[data][split]") {
  std::vector<long> train;
  for (long i = 0; i < 100; i += 2) train.push_back(i);
  const Split a = carve_validation(train, 0.2, 7);
  const Split b = carve_validation(train, 0.2, 7);
  CHECK(a.val == b.val);
  CHECK(a.val.size() == 10);
  CHECK(a.train.size() == 40);
  CHECK(a.test.empty());
  std::vector<long> merged = a.train;
  merged.insert(merged.end(), a.val.begin(), a.val.end());
  std::sort(merged.begin(), merged.end());
  CHECK(merged == train);
  CHECK(carve_validation(train, 0.2, 8).val != a.val);
}
