// Model file format versions 2 and 3 (version 3 adds the plan section, tests/io/model_plan_test.cpp):
// a file CRC-32 over bytes 16..end covers the header too, so no single-bit flip anywhere in a file
// loads. Version 1 files (header
// unprotected) still load and say so; tests/io/fixtures/fcnn_v1.hrm is one, written by the
// version-1 writer (tests/io/fixtures/README.md).
#include <cstdint>
#include <cstring>
#include <string>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;

namespace {

std::string v1_fixture() {
  return read_file(std::string(HANDRETARGET_SOURCE_DIR) + "/tests/io/fixtures/fcnn_v1.hrm");
}

std::uint32_t u32_at(const std::string& s, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

void set_u32(std::string& s, std::size_t at, std::uint32_t v) { std::memcpy(&s[at], &v, 4); }

// A small trained model as the current writer writes it.
const std::string& v2_file() {
  static const std::string bytes = [] {
    const nlohmann::json cfg = {{"model", {{"type", "fcnn"}, {"hidden", {8, 8}}, {"between", {"batchnorm", "dropout"}}}},
                                {"data", {{"context", 2}}},
                                {"training", {{"epochs", 1}, {"batch_size", 64}, {"seed", 2}}}};
    SynthOptions so;
    so.fingers = 3;
    so.rows = 300;
    so.seed = 6;
    return serialize_trained_model(
        train_model(TrainConfig::from_json(cfg, "v2"), {synthesize(so)}, {}, TrainOptions{}).model);
  }();
  return bytes;
}

// Flips one random bit of bytes [from, to) per trial; returns how many flipped files loaded.
int loaded_after_flips(const std::string& file, std::size_t from, std::size_t to, int trials, std::uint64_t seed) {
  Rng rng(seed);
  int loaded = 0;
  for (int t = 0; t < trials; ++t) {
    std::string f = file;
    const std::size_t bit = from * 8 + rng.below((to - from) * 8);
    f[bit / 8] = static_cast<char>(f[bit / 8] ^ (1 << (bit % 8)));
    try {
      parse_trained_model(f, "flipped.hrm");
      ++loaded;
    } catch (const ParseError&) {
    }
  }
  return loaded;
}

}  // namespace

TEST_CASE("crc32 is the IEEE/zlib CRC-32", "[io][model-file][format]") {
  // The standard check value of CRC-32/ISO-HDLC (zlib's crc32) for "123456789".
  CHECK(crc32("123456789") == 0xCBF43926u);
  CHECK(crc32("") == 0u);
}

TEST_CASE("the writer writes version 3 with a file checksum over bytes 16..end", "[io][model-file][format]") {
  const std::string& f = v2_file();
  CHECK(std::memcmp(f.data(), "HRTMODEL", 8) == 0);
  CHECK(u32_at(f, 8) == 3u);
  CHECK(u32_at(f, 12) == crc32(std::string_view(f).substr(16)));
  const ParsedModelFile p = parse_model_file(f, "v2.hrm");
  CHECK(p.format_version == 3u);
  CHECK(p.header_protected);
  const TrainedModel m = parse_trained_model(f, "v2.hrm");
  CHECK(m.format_version == 3u);
  CHECK(m.header_protected);
  CHECK(m.file_warning().empty());
  CHECK_THAT(m.summary(), !Catch::Contains("unprotected"));
}

TEST_CASE("every single-bit flip anywhere in a version-2 file is refused", "[io][model-file][format]") {
  const std::string& f = v2_file();
  CHECK(loaded_after_flips(f, 0, f.size(), 200, 17) == 0);
  // A flip past the prefix (here in the header's JSON) names the checksum and both values.
  std::string g = f;
  g[40] = static_cast<char>(g[40] ^ 0x04);
  CHECK_THROWS_WITH(parse_model_file(g, "g.hrm"),
                    Catch::StartsWith("g.hrm: checksum mismatch: the file is corrupt (stored crc32 0x") &&
                        Catch::Contains(", computed 0x"));
}

TEST_CASE("a version-1 file still loads, reported as having an unprotected header", "[io][model-file][format]") {
  const std::string v1 = v1_fixture();
  REQUIRE(u32_at(v1, 8) == 1u);
  REQUIRE(u32_at(v1, 12) == 0u);
  const TrainedModel m = parse_trained_model(v1, "fcnn_v1.hrm");
  CHECK(m.format_version == 1u);
  CHECK_FALSE(m.header_protected);
  CHECK_THAT(m.file_warning(), Catch::Contains("format version 1") && Catch::Contains("unprotected header"));
  CHECK_THAT(m.summary(), Catch::Contains("unprotected header"));
  CHECK(m.context() == 2);

  // Saving it again writes the current version, with the same predictions.
  const std::string again = serialize_trained_model(m);
  CHECK(u32_at(again, 8) == 3u);
  const TrainedModel m2 = parse_trained_model(again, "again.hrm");
  CHECK(m2.header_protected);
  Eigen::MatrixXd x(3, 8);
  x.setConstant(0.25);
  x(1, 3) = 0.9;
  x(2, 0) = 0.0;
  CHECK(m2.predict_angles(x) == m.predict_angles(x));
}

TEST_CASE("in a version-1 file header flips can load: what version 2 fixes", "[io][model-file][format]") {
  // The weakness version 2 removes: the version-1 checksum covers the data only, so flips in
  // the header's digits and spaces go unnoticed (docs/model-format.md, Version 1).
  // The same flips as the version-2 test above; `-s` shows how many loaded.
  const std::string v1 = v1_fixture();
  CHECK(loaded_after_flips(v1, 0, v1.size(), 200, 17) > 0);
}

TEST_CASE("unknown format versions are refused naming both versions", "[io][model-file][format]") {
  std::string f = v2_file();
  set_u32(f, 8, 4);
  CHECK_THROWS_WITH(parse_model_file(f, "new.hrm"),
                    Catch::Contains("new.hrm") && Catch::Contains("format version 4") && Catch::Contains("1 to 3"));
  set_u32(f, 8, 0);
  CHECK_THROWS_WITH(parse_model_file(f, "zero.hrm"), Catch::Contains("format version 0"));
}

TEST_CASE("a non-zero reserved field in a version-1 file is refused", "[io][model-file][format]") {
  std::string v1 = v1_fixture();
  set_u32(v1, 12, 5);
  CHECK_THROWS_AS(parse_model_file(v1, "res.hrm"), ParseError);
  CHECK_THROWS_WITH(parse_model_file(v1, "res.hrm"),
                    Catch::Contains("res.hrm") && Catch::Contains("bytes 12-15") &&
                        Catch::Contains("reserved field is 5") && Catch::Contains("must be 0"));
}
