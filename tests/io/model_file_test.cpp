#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/sha256.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;

namespace {
std::string small_file() {
  Matrix a(2, 3), b(1, 2);
  a << 1, 2, 3, 4, 5, 6;
  b << -1, 0.5f;
  return serialize_model_file({{"format", "test"}}, {{"a", a}, {"b", b}});
}

void set_u64(std::string& s, std::size_t at, std::uint64_t v) { std::memcpy(&s[at], &v, 8); }
}  // namespace

TEST_CASE("model file container round-trips names, shapes and values bit for bit", "[train][model_file]") {
  const ParsedModelFile f = parse_model_file(small_file(), "x.hrm");
  REQUIRE(f.tensors.size() == 2);
  CHECK(f.tensors[0].name == "a");
  CHECK(f.tensors[0].value(1, 2) == 6.0f);
  CHECK(f.tensors[1].value(0, 1) == 0.5f);
  CHECK(f.header["format"] == "test");
}

TEST_CASE("model file truncated at every byte offset is a clean error", "[train][model_file]") {
  const std::string full = small_file();
  for (std::size_t n = 0; n < full.size(); ++n) {
    CHECK_THROWS_AS(parse_model_file(std::string_view(full).substr(0, n), "t.hrm"), ParseError);
  }
  CHECK_THROWS_WITH(parse_model_file(std::string_view(full).substr(0, 10), "t.hrm"),
                    Catch::Contains("t.hrm") && Catch::Contains("truncated"));
}

TEST_CASE("model file rejects wrong magic, version, header length, JSON, checksum, ranges, NaN",
          "[train][model_file]") {
  const std::string good = small_file();
  std::string s = good;
  s[0] = 'X';
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("magic"));
  s = good;
  s[8] = 7;
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("version 7"));
  s = good;
  set_u64(s, 16, 1ull << 40);
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("exceeds the cap"));
  s = good;
  set_u64(s, 16, good.size());
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("past the end"));
  s = good;
  s[24] = '[';
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("not valid JSON") || Catch::Contains("JSON object"));
  s = good;
  s[s.size() - 1] ^= 0x40;  // flip a data bit
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("checksum"));

  // Hostile headers with valid checksums: ranges past the end, overlapping, overflowing shapes.
  auto with_tensors = [](const nlohmann::json& tensors, const std::string& data) {
    nlohmann::json h = {{"tensors", tensors}, {"data_bytes", data.size()}, {"data_crc32", crc32(data)}};
    const std::string hs = h.dump();
    std::string out(kModelMagic, 8);
    const std::uint32_t v = kModelFormatVersion, z = 0;
    const std::uint64_t n = hs.size();
    out.append(reinterpret_cast<const char*>(&v), 4);
    out.append(reinterpret_cast<const char*>(&z), 4);
    out.append(reinterpret_cast<const char*>(&n), 8);
    return out + hs + data;
  };
  const std::string data(16, '\0');
  CHECK_THROWS_WITH(parse_model_file(with_tensors({{{"name", "w"}, {"shape", {2, 4}}, {"offset", 0}}}, data), "m"),
                    Catch::Contains("does not fit"));
  CHECK_THROWS_WITH(parse_model_file(with_tensors({{{"name", "w"}, {"shape", {1, 2}}, {"offset", 12}}}, data), "m"),
                    Catch::Contains("run past"));
  CHECK_THROWS_WITH(parse_model_file(with_tensors({{{"name", "w"}, {"shape", {1, 2}}, {"offset", 0}},
                                                   {{"name", "v"}, {"shape", {1, 2}}, {"offset", 4}}},
                                                  data),
                                     "m"),
                    Catch::Contains("overlap"));
  CHECK_THROWS_WITH(
      parse_model_file(with_tensors({{{"name", "w"}, {"shape", {1ull << 62, 1ull << 3}}, {"offset", 0}}}, data), "m"),
      Catch::Contains("does not fit"));
  std::string nan_data(8, '\0');
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan_data[0], &nan, 4);
  CHECK_THROWS_WITH(parse_model_file(with_tensors({{{"name", "w"}, {"shape", {1, 2}}, {"offset", 0}}}, nan_data), "m"),
                    Catch::Contains("NaN"));
}

TEST_CASE("sha256 matches FIPS 180-4 vectors and sha256sum", "[train]") {
  // Expected digests from coreutils sha256sum; the 56- and 64-byte inputs cross the padding edge.
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(sha256_hex(std::string(64, '0')) == "60e05bd1b195af2f94112fa7197a5c88289058840ce7c6df9693756bc6250f55");
  CHECK(sha256_hex(std::string(1000, 'a')) == "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

TEST_CASE("atomic write replaces the old file and leaves no temp behind", "[train]") {
  const std::string path = (std::filesystem::temp_directory_path() / "hr_atomic_test.bin").string();
  write_file_atomically(path, "first");
  write_file_atomically(path, "second");
  CHECK(read_file(path) == "second");
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
  CHECK_THROWS_AS(write_file_atomically("/nonexistent-dir/x.bin", "x"), IoError);
  CHECK_THROWS_WITH(read_file("/nonexistent-dir/x.bin"), Catch::Contains("/nonexistent-dir/x.bin"));
  std::filesystem::remove(path);
}
