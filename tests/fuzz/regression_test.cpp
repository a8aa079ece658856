// Replays every input the fuzz targets ever flagged (tests/fuzz/regressions/<target>/) and the
// seed corpus (tests/fuzz/corpus/<target>/) through the fuzz targets' own checks, in every build:
// a finding stays fixed without a clang/libFuzzer build.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "fuzz/fuzz_inputs.h"
#include "handretarget/io/atomic_file.h"

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> inputs_of(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* kind : {"regressions", "corpus"}) {
    const fs::path dir = fs::path(HANDRETARGET_SOURCE_DIR) / "tests" / "fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

TEST_CASE("fuzz regressions and seeds: the CSV loaders load or refuse cleanly", "[data][csv][fuzz]") {
  const auto files = inputs_of("csv");
  REQUIRE(!files.empty());
  for (const auto& f : files) {
    INFO(f.string());
    const std::string bytes = handretarget::read_file(f.string());
    CHECK_NOTHROW(handretarget::fuzz::csv_input(bytes));
  }
}

TEST_CASE("fuzz regressions and seeds: the model-file loader loads or refuses cleanly", "[train][model-file][fuzz]") {
  const auto files = inputs_of("model_file");
  REQUIRE(!files.empty());
  for (const auto& f : files) {
    INFO(f.string());
    const std::string bytes = handretarget::read_file(f.string());
    CHECK_NOTHROW(handretarget::fuzz::model_input(bytes));
  }
}

TEST_CASE("fuzz regressions and seeds: the hello parser accepts or refuses cleanly", "[serve][hello][fuzz]") {
  const auto files = inputs_of("hello");
  REQUIRE(files.size() >= 4);
  int accepted = 0;
  for (const auto& f : files) {
    INFO(f.string());
    const std::string bytes = handretarget::read_file(f.string());
    const std::span<const std::byte> b(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size());
    CHECK_NOTHROW(handretarget::fuzz::hello_input(b));
    if (handretarget::parse_hello(b).state == handretarget::HelloState::kAccepted) ++accepted;
  }
  CHECK(accepted >= 3);  // the seeds are mostly valid hellos, for mutations to start from
}

// Seeds that do not load would only teach the fuzzer the loader's refusals: after a format
// change they are regenerated (tests/fuzz/corpus/make_model_file_seeds.py).
TEST_CASE("fuzz seeds: every model-file seed loads", "[train][model-file][fuzz]") {
  const fs::path dir = fs::path(HANDRETARGET_SOURCE_DIR) / "tests" / "fuzz" / "corpus" / "model_file";
  int seeds = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().filename() == "README.md") continue;
    INFO(e.path().string());
    const std::string bytes = handretarget::read_file(e.path().string());
    const bool whole = bytes.compare(0, 8, std::string(handretarget::kModelMagic, 8)) == 0;
    CHECK_NOTHROW(handretarget::parse_trained_model(whole ? bytes : handretarget::fuzz::detail::frame_model_file(bytes),
                                                    e.path().filename().string()));
    ++seeds;
  }
  CHECK(seeds >= 2);
}

// Found by model_file_fuzzer: nlohmann::json throws out_of_range (406), not parse_error, for a
// number too large for a double, and it escaped parse_model_file as a foreign exception.
TEST_CASE("model file: a header number that overflows a double is a ParseError", "[train][model-file][fuzz]") {
  const std::string header = R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "x": 1e999})";
  std::string file(handretarget::kModelMagic, sizeof handretarget::kModelMagic);
  // Version 1 (no file checksum to fill in), so the parser reaches the JSON.
  for (std::uint64_t v : {std::uint64_t{1}, std::uint64_t{0}}) {
    for (int i = 0; i < 4; ++i) file.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
  for (int i = 0; i < 8; ++i) file.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xffu));
  file += header;
  CHECK_THROWS_AS(handretarget::parse_model_file(file, "big.hrm"), handretarget::ParseError);
  CHECK_THROWS_WITH(handretarget::parse_model_file(file, "big.hrm"), Catch::Contains("big.hrm"));
}
