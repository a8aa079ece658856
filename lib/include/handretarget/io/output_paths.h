// Checks a tool runs on its file arguments before doing any work, so that a typo in a command
// line cannot destroy a user's file: no output may be an input or another output.
//
// Files are compared by identity where both exist (same device and inode, through symlinks and
// hard links: std::filesystem::equivalent), else by their absolute paths with "." and ".."
// and existing symlinks resolved (std::filesystem::weakly_canonical), so "./x.csv", "dir/../x.csv"
// and a symlinked directory are the same file as "x.csv".
#pragma once

#include <string>
#include <vector>

namespace handretarget {

// A path and the option it came from, for messages: {"--data", "x.csv"}.
struct PathArg {
  std::string option;
  std::string path;
};

// Whether a and b name the same file (see above). Never throws.
bool same_file(const std::string& a, const std::string& b);

// ConfigError naming both options if an output is the same file as an input
// ("--out x.csv is the same file as --data x.csv; refusing to overwrite an input") or as
// another output ("--metrics m.json and --out m.json are the same file; ...").
void require_distinct_outputs(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs);

// Checks, before any work, that the file output.path can be written at the end: it is not a
// directory, a FIFO, a device node or a socket (which the final rename would replace), and its
// directory exists, is a directory and is writable. IoError naming the
// option otherwise ("--metrics out/m.json: directory out does not exist").
void check_output_file(const PathArg& output);

// The same for an output directory that will be created if missing (--plots, the suite's
// --out): an existing path must be a writable directory; otherwise its nearest existing
// ancestor must be one.
void check_output_directory(const PathArg& output);

}  // namespace handretarget
