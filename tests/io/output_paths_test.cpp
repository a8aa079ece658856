// require_distinct_outputs: an output may be neither an input nor another output, whatever the
// spelling (./x, dir/../x, a symlink, a hard link, a symlinked directory).
#include <catch2/catch.hpp>

#ifndef _WIN32
#include <unistd.h>
#endif

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "handretarget/core/errors.h"
#include "handretarget/io/output_paths.h"
#include "support/scratch_dir.h"
#ifndef _WIN32
#include "support/special_files.h"
#endif

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

// A fresh directory per test case, made the working directory so that relative spellings
// ("x.csv", "./x.csv") mean files in it.
class ScratchDir : public test::ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) : test::ScratchDir("paths-" + name), cwd_(path()) {}

 private:
  test::WorkingDirectory cwd_;
};

void touch(const fs::path& p, const std::string& text = "data\n") { std::ofstream(p) << text; }

}  // namespace

TEST_CASE("output paths: an output spelled like an input, or as ./ or dir/.., is refused", "[io][paths]") {
  ScratchDir d("spelling");
  touch("x.csv");
  fs::create_directories("sub");
  for (const std::string& out :
       std::vector<std::string>{"x.csv", "./x.csv", "sub/../x.csv", (d.path() / "x.csv").string()}) {
    INFO(out);
    CHECK_THROWS_AS(require_distinct_outputs({{"--data", "x.csv"}}, {{"--out", out}}), ConfigError);
    CHECK_THROWS_WITH(require_distinct_outputs({{"--data", "x.csv"}}, {{"--out", out}}),
                      "--out " + out + " is the same file as --data x.csv; refusing to overwrite an input");
  }
}

TEST_CASE("output paths: a symlink or hard link to an input is refused", "[io][paths]") {
  ScratchDir d("links");
  touch("x.csv");
#ifdef _WIN32
  // Creating symbolic links needs a privilege (or developer mode) on Windows; the hard link and
  // the spellings are checked in the other cases.
  std::puts("SKIPPED: symbolic links need SeCreateSymbolicLinkPrivilege on Windows");
  return;
#endif
  fs::create_symlink("x.csv", "soft.csv");
  fs::create_hard_link("x.csv", "hard.csv");
  fs::create_directories("real");
  touch("real/y.csv");
  fs::create_directory_symlink("real", "alias");
  CHECK_THROWS_WITH(require_distinct_outputs({{"--in", "x.csv"}}, {{"--out", "soft.csv"}}),
                    Catch::Contains("--out soft.csv is the same file as --in x.csv"));
  CHECK_THROWS_WITH(require_distinct_outputs({{"--in", "x.csv"}}, {{"--out", "hard.csv"}}),
                    Catch::Contains("--out hard.csv is the same file as --in x.csv"));
  // The input given through the link, the output by its real name.
  CHECK_THROWS_AS(require_distinct_outputs({{"--in", "soft.csv"}}, {{"--out", "x.csv"}}), ConfigError);
  CHECK_THROWS_AS(require_distinct_outputs({{"--in", "real/y.csv"}}, {{"--out", "alias/y.csv"}}), ConfigError);
  // A hard link is the same file even though neither path resolves to the other.
  CHECK(same_file("hard.csv", "x.csv"));
  CHECK_FALSE(fs::weakly_canonical("hard.csv") == fs::weakly_canonical("x.csv"));
}

TEST_CASE("output paths: outputs that do not exist yet pass, unless two are the same", "[io][paths]") {
  ScratchDir d("fresh");
  touch("x.csv");
  CHECK_NOTHROW(require_distinct_outputs({{"--data", "x.csv"}}, {{"--out", "model.hrm"}, {"--metrics", "m.json"}}));
  // A file with the same contents is a different file.
  touch("copy.csv");
  touch("x2.csv");
  CHECK_NOTHROW(require_distinct_outputs({{"--data", "x2.csv"}}, {{"--out", "copy.csv"}}));
  CHECK_THROWS_WITH(require_distinct_outputs({{"--data", "x.csv"}}, {{"--out", "m.json"}, {"--metrics", "./m.json"}}),
                    "--out m.json and --metrics ./m.json are the same file; give each output its own path");
  // An output in a directory that does not exist yet, spelled two ways.
  CHECK_THROWS_AS(require_distinct_outputs({}, {{"--plots", "p/a.svg"}, {"--out", "p/./a.svg"}}), ConfigError);
  CHECK_NOTHROW(require_distinct_outputs({}, {{"--plots", "p/a.svg"}, {"--out", "p/b.svg"}}));
}

TEST_CASE("output paths: every input is checked against every output", "[io][paths]") {
  ScratchDir d("many");
  touch("a.csv");
  touch("b.csv");
  touch("c.json");
  const std::vector<PathArg> inputs = {{"--config", "c.json"}, {"--data", "a.csv"}, {"--data", "b.csv"}};
  CHECK_NOTHROW(require_distinct_outputs(inputs, {{"--out", "m.hrm"}, {"--metrics", "m.json"}}));
  CHECK_THROWS_WITH(require_distinct_outputs(inputs, {{"--out", "m.hrm"}, {"--metrics", "b.csv"}}),
                    Catch::StartsWith("--metrics b.csv is the same file as --data b.csv"));
  CHECK_THROWS_WITH(require_distinct_outputs(inputs, {{"--out", "c.json"}}),
                    Catch::StartsWith("--out c.json is the same file as --config c.json"));
}

namespace {
// A directory no file can be created in: a read-only one for a normal user; as root (who may
// write anywhere permissions allow) /sys, which refuses new files even for root. Empty if
// neither works here.
std::string unwritable_dir(const fs::path& scratch) {
#ifdef _WIN32
  // Read-only attributes do not stop file creation in a Windows directory (ACLs would).
  (void)scratch;
  return "";
#else
  if (::geteuid() != 0) {
    const fs::path ro = scratch / "read-only";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    return ro.string();
  }
  std::error_code ec;
  if (fs::is_directory("/sys", ec)) {
    std::ofstream probe("/sys/handretarget-probe");
    if (!probe) return "/sys";
  }
  return "";
#endif
}
}  // namespace

TEST_CASE("output locations: a missing, non-directory or unwritable place is refused, naming the option",
          "[io][paths]") {
  ScratchDir d("locations");
  touch("file.txt");
  fs::create_directories("plots");
  CHECK_NOTHROW(check_output_file({"--metrics", "m.json"}));
  CHECK_NOTHROW(check_output_file({"--metrics", "plots/m.json"}));
  CHECK_NOTHROW(check_output_file({"--out", "file.txt"}));  // replacing an existing file is fine
  CHECK_THROWS_AS(check_output_file({"--metrics", "nodir/m.json"}), IoError);
  CHECK_THROWS_WITH(check_output_file({"--metrics", "nodir/m.json"}),
                    "--metrics nodir/m.json: directory nodir does not exist");
  CHECK_THROWS_WITH(check_output_file({"--out", "plots"}), "--out plots: is a directory; give a file path");
  CHECK_THROWS_WITH(check_output_file({"--out", "file.txt/m.hrm"}),
                    "--out file.txt/m.hrm: file.txt is not a directory");
  CHECK_THROWS_AS(check_output_file({"--out", ""}), ConfigError);

  CHECK_NOTHROW(check_output_directory({"--plots", "plots"}));
  CHECK_NOTHROW(check_output_directory({"--plots", "new/deeper/still"}));  // created later
  CHECK_FALSE(fs::exists("new"));                                          // but not by the check
  CHECK_THROWS_WITH(check_output_directory({"--plots", "file.txt"}), "--plots file.txt: file.txt is not a directory");
  CHECK_THROWS_WITH(check_output_directory({"--plots", "file.txt/sub"}),
                    "--plots file.txt/sub: file.txt is not a directory");
  // The probe leaves nothing behind.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(".")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"file.txt", "plots"});

  const std::string ro = unwritable_dir(d.path());
  if (ro.empty()) {
    WARN("no unwritable directory here: the permission checks did not run");
    return;
  }
  CHECK_THROWS_WITH(check_output_file({"--metrics", ro + "/m.json"}),
                    Catch::StartsWith("--metrics " + ro + "/m.json: cannot create files in directory " + ro + " ("));
  CHECK_THROWS_WITH(check_output_directory({"--plots", ro + "/p/q"}),
                    Catch::StartsWith("--plots " + ro + "/p/q: cannot create files in directory " + ro + " ("));
#ifndef _WIN32
  if (::geteuid() != 0) fs::permissions(ro, fs::perms::owner_all);
#endif
}

#ifndef _WIN32  // FIFOs, device nodes and Unix sockets are POSIX

TEST_CASE("output locations: an existing FIFO, device node or socket is refused, naming the option", "[io][paths]") {
  ScratchDir d("special");
  test::make_fifo("out.fifo");
  CHECK_THROWS_AS(check_output_file({"--metrics", "out.fifo"}), IoError);
  CHECK_THROWS_WITH(check_output_file({"--metrics", "out.fifo"}),
                    "--metrics out.fifo: is a FIFO, not a regular file; refusing to replace it: give a file path");
  test::make_socket_file("out.sock");
  CHECK_THROWS_WITH(check_output_file({"--out", "out.sock"}),
                    "--out out.sock: is a socket, not a regular file; refusing to replace it: give a file path");
  if (test::make_null_device("null")) {
    CHECK_THROWS_WITH(check_output_file({"--metrics", "null"}),
                      "--metrics null: is a character device, not a regular file; refusing to replace it: give a "
                      "file path");
  } else {
    WARN("SKIPPED: device node case: mknod is not permitted here");
  }
  // Through a symlink, what it points to decides.
  fs::create_symlink("out.fifo", "link");
  CHECK_THROWS_WITH(check_output_file({"--out", "link"}), Catch::StartsWith("--out link: is a FIFO"));
  CHECK(test::kind_of("out.fifo") == "fifo");
}

#endif
