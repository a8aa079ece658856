// Atomic writes with a unique temporary per writer, and whole-file reads that say what is wrong.
#include <catch2/catch.hpp>

#ifndef _WIN32
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "support/scratch_dir.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

struct TempDir : test::ScratchDir {
  fs::path dir;
  explicit TempDir(const std::string& name) : test::ScratchDir("fileio-" + name), dir(path()) {}
};

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Names in dir other than the given ones (leftover temporaries).
std::vector<std::string> others(const fs::path& dir, const std::vector<std::string>& expected) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (std::find(expected.begin(), expected.end(), n) == expected.end()) out.push_back(n);
  }
  return out;
}

}  // namespace

TEST_CASE("file io: two concurrent writers to one target both succeed, the result is one of them whole",
          "[core][file_io]") {
  TempDir d("concurrent");
  const std::string target = (d.dir / "hand.hrm").string();
  // Different sizes too, so that a mix of the two (one truncating the other's file) shows.
  const std::string a(3 << 20, 'a'), b(2 << 20, 'b');
  constexpr int kRounds = 30;
  int failures_a = 0, failures_b = 0;
  std::string first_error;
  auto writer = [&](const std::string& bytes, int& failures) {
    for (int i = 0; i < kRounds; ++i) {
      try {
        write_file_atomically(target, bytes);
      } catch (const IoError& e) {
        ++failures;
        if (first_error.empty()) first_error = e.what();
      }
    }
  };
  std::thread ta(writer, std::cref(a), std::ref(failures_a));
  std::thread tb(writer, std::cref(b), std::ref(failures_b));
  ta.join();
  tb.join();
  INFO(first_error);
  CHECK(failures_a == 0);
  CHECK(failures_b == 0);
  const std::string got = bytes_of(target);
  CHECK((got == a || got == b));
  CHECK(others(d.dir, {"hand.hrm"}).empty());
}

TEST_CASE("file io: the written file has the usual permissions and replaces the old one", "[core][file_io]") {
  TempDir d("perm");
  const fs::path target = d.dir / "m.json";
#ifndef _WIN32
  const mode_t old_mask = ::umask(022);
#endif
  write_file_atomically(target.string(), "one");
  write_file_atomically(target.string(), "two");
  CHECK(bytes_of(target) == "two");
#ifndef _WIN32  // POSIX modes; Windows files inherit their directory's ACL
  ::umask(old_mask);
  struct stat st {};
  REQUIRE(::stat(target.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0644);  // as fopen would give under umask 022, not a mkstemp 0600
#endif
  CHECK(temporary_prefix("dir/m.json") == ".m.json.tmp-");
  CHECK(others(d.dir, {"m.json"}).empty());
}

TEST_CASE("file io: a failed write leaves no temporary and the old file intact", "[core][file_io]") {
  TempDir d("failed");
  // The target is a directory: the rename fails after the temporary was written.
  fs::create_directories(d.dir / "out");
  CHECK_THROWS_WITH(write_file_atomically((d.dir / "out").string(), "x"),
                    (d.dir / "out").string() + ": is a directory; cannot replace it with a file");
  CHECK(others(d.dir, {"out"}).empty());
  // A directory that does not exist: no temporary can be created.
  CHECK_THROWS_WITH(write_file_atomically((d.dir / "missing" / "m.json").string(), "x"),
                    Catch::StartsWith((d.dir / "missing" / "m.json").string() + ": cannot create a temporary file") &&
                        Catch::Contains("No such file or directory"));

#ifndef _WIN32  // RLIMIT_FSIZE and fork are POSIX
  // A write that fails half-way (the file size limit, EFBIG), in a child so that the limit
  // does not outlive the test.
  const fs::path target = d.dir / "big.bin";
  write_file_atomically(target.string(), "old contents");
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      write_file_atomically(target.string(), std::string(1 << 20, 'z'));
      ::_exit(2);  // should have failed
    } catch (const IoError& e) {
      ::_exit(std::string(e.what()).find("File too large") != std::string::npos ? 0 : 3);
    } catch (...) {
      ::_exit(4);
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(bytes_of(target) == "old contents");
  CHECK(others(d.dir, {"out", "big.bin"}).empty());
#endif
}

TEST_CASE("file io: reading a directory or a missing file names the path and the problem", "[core][file_io]") {
  TempDir d("read");
  CHECK_THROWS_WITH(read_file(d.dir.string()), d.dir.string() + ": is a directory, not a file");
  CHECK_THROWS_WITH(read_file((d.dir / "nope").string()),
                    (d.dir / "nope").string() + ": cannot open (No such file or directory)");
  write_file_atomically((d.dir / "f").string(), std::string("a\0b", 3));
  CHECK(read_file((d.dir / "f").string()) == std::string("a\0b", 3));
  write_file_atomically((d.dir / "empty").string(), "");
  CHECK(read_file((d.dir / "empty").string()).empty());
}
