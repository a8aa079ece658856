// A file this process creates and appends to, never one that exists: for logs written while a
// program runs (serve --record), where an existing file must never be overwritten or appended
// to. Paths are UTF-8.
#pragma once

#include <string>
#include <string_view>

namespace handretarget {

class NewFile {
 public:
  // Creates path exclusively (O_EXCL; CREATE_NEW on Windows). IoError "<path>: already exists;
  // an existing file is never overwritten" if anything is there (a symlink included), or
  // naming the path and the OS error if it cannot be created.
  explicit NewFile(const std::string& path);
  NewFile(const NewFile&) = delete;
  NewFile& operator=(const NewFile&) = delete;
  ~NewFile();

  // Hands bytes to the operating system (one write call or more, no buffering here): once it
  // returns they survive the process being killed. IoError naming the path if a write fails.
  void append(std::string_view bytes);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
#ifdef _WIN32
  void* handle_ = nullptr;
#else
  int fd_ = -1;
#endif
};

}  // namespace handretarget
