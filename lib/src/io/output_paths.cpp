#include "handretarget/io/output_paths.h"

#include <filesystem>
#include <system_error>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/core/paths.h"

namespace handretarget {

namespace fs = std::filesystem;

namespace {

// The path with ".", ".." and the symlinks of its existing part resolved; the spelling itself
// if even that fails (an unreadable directory on the way).
fs::path resolved(const std::string& p) {
  std::error_code ec;
  fs::path abs = fs::absolute(utf8_path(p), ec);
  if (ec) return utf8_path(p).lexically_normal();
  fs::path r = fs::weakly_canonical(abs, ec);
  return ec ? abs.lexically_normal() : r;
}

// IoError unless dir (an existing path) is a directory a file can be created in.
void require_writable_directory(const PathArg& output, const fs::path& dir) {
  const std::string shown = dir.empty() ? "." : utf8_name(dir);
  std::error_code ec;
  if (!fs::is_directory(dir.empty() ? fs::path(".") : dir, ec)) {
    throw IoError(output.option + " " + output.path + ": " + shown + " is not a directory");
  }
  if (const std::string err = directory_write_error(utf8_name(dir)); !err.empty()) {
    throw IoError(output.option + " " + output.path + ": cannot create files in directory " + shown + " (" + err + ")");
  }
}

}  // namespace

void check_output_file(const PathArg& output) {
  if (output.path.empty()) throw ConfigError(output.option + ": the path is empty");
  std::error_code ec;
  if (fs::is_directory(utf8_path(output.path), ec)) {
    throw IoError(output.option + " " + output.path + ": is a directory; give a file path");
  }
  // A FIFO or a device would be replaced by a regular file (as root, even /dev/null).
  if (const std::string kind = non_regular_kind(output.path); !kind.empty()) {
    throw IoError(output.option + " " + output.path + ": is " + kind +
                  ", not a regular file; refusing to replace it: give a file path");
  }
  const fs::path dir = utf8_path(output.path).parent_path();
  if (!dir.empty() && !fs::exists(dir, ec)) {
    throw IoError(output.option + " " + output.path + ": directory " + utf8_name(dir) + " does not exist");
  }
  require_writable_directory(output, dir);
}

void check_output_directory(const PathArg& output) {
  if (output.path.empty()) throw ConfigError(output.option + ": the path is empty");
  std::error_code ec;
  fs::path p = utf8_path(output.path);
  // The nearest existing ancestor decides: create_directories makes the rest.
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  if (p.empty() && utf8_path(output.path).is_absolute()) p = utf8_path(output.path).root_path();
  if (!p.empty() && !fs::is_directory(p, ec)) {
    throw IoError(output.option + " " + output.path + ": " + utf8_name(p) + " is not a directory");
  }
  require_writable_directory(output, p);
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  // status() follows symlinks: a link to the input is the input.
  const fs::path pa = utf8_path(a), pb = utf8_path(b);
  if (fs::exists(fs::status(pa, ea)) && fs::exists(fs::status(pb, eb))) {
    std::error_code ec;
    const bool eq = fs::equivalent(pa, pb, ec);
    if (!ec) return eq;
  }
  return resolved(a) == resolved(b);
}

void require_distinct_outputs(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const PathArg& out = outputs[i];
    for (const PathArg& in : inputs) {
      if (same_file(out.path, in.path)) {
        throw ConfigError(out.option + " " + out.path + " is the same file as " + in.option + " " + in.path +
                          "; refusing to overwrite an input");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (same_file(out.path, outputs[j].path)) {
        throw ConfigError(outputs[j].option + " " + outputs[j].path + " and " + out.option + " " + out.path +
                          " are the same file; give each output its own path");
      }
    }
  }
}

}  // namespace handretarget
