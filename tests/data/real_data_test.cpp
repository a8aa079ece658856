#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"

using namespace handretarget;

TEST_CASE("real recordings load with the README's row counts", "[data][real]") {
  const std::filesystem::path dir = HANDRETARGET_SHARED_DATA_DIR;
  if (!std::filesystem::is_directory(dir)) {
    WARN("SKIPPED: real glove recordings not found at " + dir.string());
    return;
  }
  const std::pair<const char*, long> files[] = {
      {"hand_dataset_3_fingers.csv", 11377}, {"hand_dataset_4.csv", 3349}, {"hand_dataset_5.csv", 2987}};
  std::vector<std::string> paths;
  for (const auto& [name, rows] : files) {
    const std::string path = (dir / name).string();
    INFO(path);
    const Recording rec = load_recording(path);
    CHECK(rec.layout.letters() == "TIM");
    CHECK(rec.rows() == rows);
    CHECK(rec.lines.back() == rows + 1);
    CHECK(rec.timestamps.empty());
    CHECK(rec.inputs.minCoeff() >= 0.0);
    CHECK(rec.inputs.maxCoeff() <= 1.0);
    CHECK(rec.angles.minCoeff() > -180.0);
    CHECK(rec.angles.maxCoeff() <= 180.0);
    paths.push_back(path);
  }
  CHECK(load_recordings(paths).size() == 3);

  const std::string old = (dir / "hand_dataset_2_no_abduction.csv").string();
  try {
    load_recording(old);
    FAIL("hand_dataset_2_no_abduction.csv should not load without allow_missing_abduction");
  } catch (const ParseError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::StartsWith(old + ":1: column 'ThumbAbduction': missing"));
    CHECK_THAT(msg, Catch::Contains("4 inputs ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction"));
  }
  CsvOptions opt;
  opt.allow_missing_abduction = true;
  const Recording rec = load_recording(old, opt);
  CHECK(rec.rows() == 3041);
  CHECK(rec.warnings.size() == 1);
}
