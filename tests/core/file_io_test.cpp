// Atomic writes with a unique temporary per writer, and whole-file reads that say what is wrong.
#include <catch2/catch.hpp>

#ifndef _WIN32
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "support/scratch_dir.h"
#ifndef _WIN32
#include "support/special_files.h"
#endif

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
  // The target is a directory: refused before a temporary is made.
  fs::create_directories(d.dir / "out");
  CHECK_THROWS_WITH(write_file_atomically((d.dir / "out").string(), "x"),
                    (d.dir / "out").string() + ": is a directory, not a regular file; refusing to replace it");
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

#ifndef _WIN32  // FIFOs, device nodes and Unix sockets are POSIX

TEST_CASE("file io: an existing FIFO, device node, socket or directory is never replaced", "[core][file_io]") {
  TempDir d("special");
  struct Kind {
    std::string name, message, kind;
  };
  std::vector<Kind> kinds;
  test::make_fifo((d.dir / "fifo").string());
  kinds.push_back({"fifo", "is a FIFO", "fifo"});
  if (test::make_null_device((d.dir / "null").string())) {
    kinds.push_back({"null", "is a character device", "char"});
  } else {
    WARN("SKIPPED: device node case: mknod is not permitted here");
  }
  test::make_socket_file((d.dir / "sock").string());
  kinds.push_back({"sock", "is a socket", "socket"});
  fs::create_directories(d.dir / "dir");
  kinds.push_back({"dir", "is a directory", "dir"});
  // A symlink to one is the same: rename would replace the link, but what it points to decides.
  fs::create_symlink(d.dir / "fifo", d.dir / "link");
  kinds.push_back({"link", "is a FIFO", "symlink"});
  std::vector<std::string> names;
  for (const Kind& k : kinds) {
    const std::string path = (d.dir / k.name).string();
    INFO(path);
    CHECK_THROWS_AS(write_file_atomically(path, "x"), IoError);
    CHECK_THROWS_WITH(write_file_atomically(path, "x"),
                      path + ": " + k.message + ", not a regular file; refusing to replace it");
    CHECK(test::kind_of(path) == k.kind);
    CHECK(non_regular_kind(path) == k.message.substr(3));
    names.push_back(k.name);
  }
  CHECK(others(d.dir, names).empty());  // no temporary left
  // A regular file, a symlink to one and a missing path are written as before.
  write_file_atomically((d.dir / "file").string(), "old");
  CHECK(non_regular_kind((d.dir / "file").string()).empty());
  CHECK(non_regular_kind((d.dir / "missing").string()).empty());
  write_file_atomically((d.dir / "file").string(), "new");
  CHECK(bytes_of(d.dir / "file") == "new");
}

TEST_CASE("file io: bounded reads stop at the first byte past the limit, from files, devices and pipes",
          "[core][file_io]") {
  TempDir d("bounded");
  const ReadLimit config{"a config file", 1 << 20, 0};
  const ReadLimit csv{"a CSV file", 8 << 20, 1000};
  const auto t0 = std::chrono::steady_clock::now();
  // /dev/zero: endless, and one endless line.
  CHECK_THROWS_WITH(read_file("/dev/zero", config),
                    "/dev/zero: more than 1 MiB (1048576 bytes), the limit for a config file");
  CHECK_THROWS_WITH(read_file("/dev/zero", csv),
                    "/dev/zero: line 1 is longer than 1000 bytes, the limit for a line of a CSV file");
  // Exactly at each limit is fine; one byte more is not.
  const std::string at = (d.dir / "at").string();
  write_file_atomically(at, std::string(1 << 20, 'a'));
  CHECK(read_file(at, config).size() == (1u << 20));
  write_file_atomically(at, std::string((1 << 20) + 1, 'a'));
  CHECK_THROWS_WITH(read_file(at, config), at + ": more than 1 MiB (1048576 bytes), the limit for a config file");
  write_file_atomically(at, "a\n" + std::string(1000, 'b') + "\nc\n" + std::string(1000, 'd'));
  CHECK(read_file(at, csv).size() == 2005);
  write_file_atomically(at, "a\n" + std::string(1000, 'b') + "\nc\n" + std::string(1001, 'd') + "\ne\n");
  CHECK_THROWS_WITH(read_file(at, csv), at + ": line 4 is longer than 1000 bytes, the limit for a line of a CSV file");
  // Lines are counted across the reader's 1 MiB chunks: a long line straddling the boundary.
  std::string lines;
  while (lines.size() < (1u << 20) - 500) lines += "0.25,0.5\n";
  const long line_no = static_cast<long>(std::count(lines.begin(), lines.end(), '\n')) + 1;
  write_file_atomically(at, lines + std::string(1000, 'x') + "\n" + std::string(1000, 'x'));
  CHECK(read_file(at, csv).size() == lines.size() + 2001);
  write_file_atomically(at, lines + std::string(1001, 'y') + "\n");
  CHECK_THROWS_WITH(read_file(at, csv), at + ": line " + std::to_string(line_no) +
                                            " is longer than 1000 bytes, the limit for a line of a CSV file");
  // A pipe (a FIFO fed by a thread) that would never end: stopped at the limit, and the writer
  // sees its reader go away.
  const std::string fifo = (d.dir / "fifo").string();
  test::make_fifo(fifo);
  {
    std::uint64_t offered = 0;
    test::FifoWriter w(fifo, [&offered] {
      offered += 4096;
      return offered > (64u << 20) ? std::string() : std::string(4096, '7') + "\n";
    });
    CHECK_THROWS_WITH(read_file(fifo, config), fifo + ": more than 1 MiB (1048576 bytes), the limit for a config file");
    w.join();
    CHECK(w.reader_closed());
    CHECK(w.written() < (4u << 20));
  }
  // A pipe within the limits reads whole, once.
  {
    test::FifoWriter w(fifo, test::FifoWriter::once("a,b\n1,2\n"));
    CHECK(read_file(fifo, csv) == "a,b\n1,2\n");
  }
  // FileReader: pieces of a pipe in order, short only at its end.
  {
    test::FifoWriter w(fifo, test::FifoWriter::once("HRTMODEL and the rest"));
    FileReader r(fifo);
    std::string got;
    CHECK(r.read(got, 8) == 8);
    CHECK(got == "HRTMODEL");
    CHECK(r.read(got, 100) == 13);
    CHECK(got == "HRTMODEL and the rest");
    CHECK(r.read(got, 100) == 0);
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 2.0);
}

#endif
