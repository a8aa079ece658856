#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/sha256.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/trainer.h"
#include "serve/serve_test_util.h"
#include "support/scratch_dir.h"
#ifndef _WIN32
#include "support/special_files.h"
#endif

using namespace handretarget;

namespace {
std::string small_file() {
  Matrix a(2, 3), b(1, 2);
  a << 1, 2, 3, 4, 5, 6;
  b << -1, 0.5f;
  return serialize_model_file({{"format", "test"}}, {{"a", a}, {"b", b}});
}

void set_u64(std::string& s, std::size_t at, std::uint64_t v) { std::memcpy(&s[at], &v, 8); }

// After editing a version-2 file: the file checksum (bytes 12..15, over bytes 16..end) that
// makes the reader look further.
std::string with_file_crc(std::string s) {
  const std::uint32_t crc = crc32(std::string_view(s).substr(16));
  std::memcpy(&s[12], &crc, 4);
  return s;
}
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
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("checksum mismatch"));
  CHECK_THROWS_WITH(parse_model_file(with_file_crc(s), "m"),
                    Catch::Contains("not valid JSON") || Catch::Contains("JSON object"));
  s = good;
  s[s.size() - 1] ^= 0x40;  // flip a data bit
  CHECK_THROWS_WITH(parse_model_file(s, "m"), Catch::Contains("checksum mismatch"));
  // With the file checksum made to match, the data checksum in the header still catches it.
  CHECK_THROWS_WITH(parse_model_file(with_file_crc(s), "m"), Catch::Contains("data checksum mismatch"));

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
    return with_file_crc(out + hs + data);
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

TEST_CASE("a header nested too deeply is refused before anything recurses into it", "[io][model-file]") {
  // 200,000 nested arrays (400 kB): copying or printing such a value recurses once per level and
  // overflowed the stack (a segfault) when the loader kept the header's "training" object.
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  const std::string header = R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "training": )" + deep + "}";
  std::string file(kModelMagic, 8);
  const std::uint32_t version = kModelFormatVersion, crc = 0;
  const std::uint64_t n = header.size();
  file.append(reinterpret_cast<const char*>(&version), 4);
  file.append(reinterpret_cast<const char*>(&crc), 4);
  file.append(reinterpret_cast<const char*>(&n), 8);
  file = with_file_crc(file + header);
  CHECK_THROWS_AS(parse_model_file(file, "deep.hrm"), ParseError);
  CHECK_THROWS_WITH(parse_model_file(file, "deep.hrm"),
                    Catch::Contains("deep.hrm") && Catch::Contains("nested deeper than 64"));
  // A string full of brackets is no nesting.
  const std::string quoted = R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "note": ")" + deep + R"(\"["})";
  std::string ok(kModelMagic, 8);
  const std::uint64_t m = quoted.size();
  ok.append(reinterpret_cast<const char*>(&version), 4);
  ok.append(reinterpret_cast<const char*>(&crc), 4);
  ok.append(reinterpret_cast<const char*>(&m), 8);
  CHECK_NOTHROW(parse_model_file(with_file_crc(ok + quoted), "quoted.hrm"));
}

#ifndef _WIN32  // FIFOs and /dev/zero are POSIX

TEST_CASE("model files are read no further than their prefix allows: /dev/zero and pipes", "[io][model_file]") {
  test::ScratchDir d("model-read");
  const auto t0 = std::chrono::steady_clock::now();
  // No magic: nothing past the 24-byte prefix is read.
  CHECK_THROWS_WITH(load_trained_model("/dev/zero"),
                    "/dev/zero: bytes 0-7: wrong magic, expected \"HRTMODEL\" (not a handretarget model file)");
  CHECK(read_model_file("/dev/zero").size() == 24);
  // A pipe with the magic and a header length over the cap, then zeros forever: refused after the
  // prefix, naming the cap.
  const std::string fifo = d / "m.fifo";
  test::make_fifo(fifo);
  {
    std::string prefix = small_file().substr(0, 24);
    set_u64(prefix, 16, kMaxHeaderBytes + 1);
    int chunks = 0;
    test::FifoWriter w(fifo, [&]() { return chunks++ == 0 ? prefix : chunks > 4096 ? std::string() : std::string(1 << 16, '\0'); });
    CHECK_THROWS_WITH(load_trained_model(fifo), fifo + ": byte 16: header length " +
                                                    std::to_string(kMaxHeaderBytes + 1) + " exceeds the cap of " +
                                                    std::to_string(kMaxHeaderBytes) + " bytes");
    w.join();
    CHECK(w.written() < (8u << 20));
  }
  // A whole model through a pipe loads like the file, with the same bytes.
  const std::string& file = test::small_fcnn_file(1);
  const std::string bytes = read_file(file);
  {
    test::FifoWriter w(fifo, test::FifoWriter::once(bytes));
    CHECK(read_model_file(fifo) == bytes);
  }
  {
    test::FifoWriter w(fifo, test::FifoWriter::once(bytes));
    CHECK(load_trained_model(fifo).summary() == load_trained_model(file).summary());
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 2.0);
}

#endif

TEST_CASE("a header that names a key twice is refused with where both are", "[io][model-file]") {
  // nlohmann::json keeps the last of two equal keys: a header could say one thing to a reader
  // that keeps the first (a C# or Python tool) and another to this one.
  const auto file_with = [](const std::string& header) {
    std::string file(kModelMagic, 8);
    const std::uint32_t version = kModelFormatVersion, crc = 0;
    const std::uint64_t n = header.size();
    file.append(reinterpret_cast<const char*>(&version), 4);
    file.append(reinterpret_cast<const char*>(&crc), 4);
    file.append(reinterpret_cast<const char*>(&n), 8);
    return with_file_crc(file + header);
  };
  const std::string dup = R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "data_bytes": 0})";
  CHECK_THROWS_AS(parse_model_file(file_with(dup), "dup.hrm"), ParseError);
  CHECK_THROWS_WITH(parse_model_file(file_with(dup), "dup.hrm"),
                    Catch::Contains("dup.hrm") && Catch::Contains("duplicate key 'data_bytes' at line 1, column 51") &&
                        Catch::Contains("the first is at line 1, column 2"));
  const std::string nested = R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "training": {"complete": true, "complete": false}})";
  CHECK_THROWS_WITH(parse_model_file(file_with(nested), "dup.hrm"), Catch::Contains("duplicate key 'complete'"));
  CHECK_NOTHROW(parse_model_file(file_with(R"({"data_bytes": 0, "data_crc32": 0, "tensors": [], "training": {"data_bytes": 1}})"), "ok.hrm"));
}
