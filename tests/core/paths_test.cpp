// UTF-8 file names reach the file system as typed: on Windows through the wide-character APIs.
// Before core/paths.h the Windows build passed them to the ANSI ones, which under code page 1252
// created "dÃ©jÃ " for "déjà" and could not open the Japanese name at all.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/paths.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"

using namespace handretarget;

namespace {

// The directory's entries as UTF-8, read back from the file system.
std::vector<std::string> listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(utf8_name(e.path().filename()));
  return names;
}

}  // namespace

TEST_CASE("paths: non-ASCII UTF-8 names are written, listed and read back unchanged", "[core][paths]") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "handretarget-paths-test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string base = utf8_name(dir);
  // "déjà vu" (in code page 1252) and "手袋" (glove, in no single-byte code page), UTF-8 bytes spelled out.
  const std::string latin = "d\xc3\xa9j\xc3\xa0 vu.bin";
  const std::string cjk = "\xe6\x89\x8b\xe8\xa2\x8b.csv";

  write_file_atomically(base + "/" + latin, "first");
  write_file_atomically(base + "/" + latin, "second");  // replaces (MoveFileExW on Windows)
  CHECK(read_file(base + "/" + latin) == "second");

  SynthOptions so;
  so.fingers = 3;
  so.rows = 50;
  const Recording rec = synthesize(so);
  write_recording(base + "/" + cjk, rec);
  const Recording back = load_recording(base + "/" + cjk);
  CHECK(back.rows() == rec.rows());
  CHECK(back.source == base + "/" + cjk);

  std::vector<std::string> names = listing(dir);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{latin, cjk});  // byte order: 'd' < 0xe6; no ".tmp" left

  std::FILE* f = open_file(base + "/" + cjk, "rb");
  CHECK(f != nullptr);
  if (f) std::fclose(f);
  CHECK(utf8_path(base + "/" + cjk) == dir / std::filesystem::path(u8"\u624b\u888b.csv"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("paths: a missing file's error names it in UTF-8", "[core][paths]") {
  const std::string missing = utf8_name(std::filesystem::temp_directory_path()) + "/no-such-\xc3\xa9.csv";
  CHECK_THROWS_AS(read_file(missing), IoError);
  CHECK_THROWS_WITH(read_file(missing), Catch::Contains("no-such-\xc3\xa9.csv") && Catch::Contains("No such file"));
  CHECK_THROWS_WITH(load_recording(missing), Catch::Contains("no-such-\xc3\xa9.csv"));
}
