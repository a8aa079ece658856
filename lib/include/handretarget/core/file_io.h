// Whole-file reads and crash-safe writes, for every layer that reads or writes files (the CSV
// loader and writer in data/, model files in io/, reports in train/). Paths are UTF-8.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace handretarget {

// The most a reader takes from one file, so that /dev/zero, an endless pipe or a file with no
// line breaks ends in a message instead of all of memory. Each kind of file has its own,
// chosen from what a valid file of that kind can be (docs/reliability.md, "Bounded reads").
struct ReadLimit {
  const char* what = "a file";          // named in the message: "the limit for a config file"
  std::uint64_t max_bytes = 0;          // the whole file
  std::uint64_t max_line_bytes = 0;     // each line, '\n' excluded; 0: lines are not bounded
};

// The whole file. IoError naming the path: "<path>: is a directory, not a file",
// "<path>: cannot open (No such file or directory)", "<path>: read failed (...)". Unbounded:
// for files the program made itself (tests, the viewer's bundle); a user's file is read with a
// ReadLimit.
std::string read_file(const std::string& path);

// The whole file, reading no more than the limit allows: IoError naming the path and the limit
// at the first byte past it ("<path>: more than 1048576 bytes, the limit for a config file",
// "<path>: line 1 is longer than 1048576 bytes, the limit for a CSV line"), without reading
// the rest.
std::string read_file(const std::string& path, const ReadLimit& limit);

// A file read in pieces from its start (pipes and devices included), for formats whose first
// bytes say how much follows (model files). IoError naming the path if it cannot be opened or
// a read fails.
class FileReader {
 public:
  explicit FileReader(const std::string& path);
  FileReader(const FileReader&) = delete;
  FileReader& operator=(const FileReader&) = delete;
  ~FileReader();
  // Appends up to n more bytes to out; fewer only at the end of the file. Returns how many.
  std::size_t read(std::string& out, std::uint64_t n);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
#ifdef _WIN32
  void* handle_ = nullptr;  // FILE*
#else
  int fd_ = -1;
#endif
};

// Replaces path with bytes so that a reader sees the old file or the new one, whole, never a
// mix: writes a temporary file in path's directory, named ".<name>.tmp-<pid>-<random>" and
// created exclusively (O_EXCL; CREATE_NEW on Windows), flushes it to disk, renames it over
// path. Two writers to one path each write their own temporary; the last rename wins. On any
// error the temporary is removed, the old file survives, and IoError names path and the OS
// error. An existing path that is not a regular file (a directory, FIFO, device node or socket,
// through symlinks) is never renamed over: IoError "<path>: is a FIFO, not a regular file;
// refusing to replace it", checked before the temporary is made and again before the rename. A crash (kill -9, power loss) before the rename can leave the temporary behind; its
// name starts with temporary_prefix(path).
void write_file_atomically(const std::string& path, std::string_view bytes);

// What kind of thing an existing path is (following symlinks), for messages: "a FIFO", "a
// character device", "a block device", "a socket", "a directory"; "" if it is a regular file
// or does not exist.
std::string non_regular_kind(const std::string& path);

// ".<name>.tmp-": how the temporaries of path are named, in path's directory.
std::string temporary_prefix(const std::string& path);

// Empty if a file can be created in the existing directory dir ("" = the current one), else
// the OS error: creates (exclusively) and removes a temporary there, so permissions, read-only
// mounts and ACLs all count as they will for a real write.
std::string directory_write_error(const std::string& dir);

}  // namespace handretarget
