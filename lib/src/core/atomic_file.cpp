#include "handretarget/core/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "handretarget/core/errors.h"

#ifdef _WIN32
#include <windows.h>
#else
#include <fcntl.h>
#include <unistd.h>
#endif

namespace handretarget {

namespace {
std::string os_error() { return std::strerror(errno); }
}  // namespace

void write_file_atomically(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError(tmp + ": cannot create (" + os_error() + ")");
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  bool synced = std::fflush(f) == 0;
#ifndef _WIN32
  synced = synced && ::fsync(::fileno(f)) == 0;
#endif
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !synced || !closed) {
    std::remove(tmp.c_str());
    throw IoError(tmp + ": write failed (" + os_error() + ")");
  }
#ifdef _WIN32
  const std::wstring wtmp(tmp.begin(), tmp.end()), wpath(path.begin(), path.end());
  if (!MoveFileExW(wtmp.c_str(), wpath.c_str(), MOVEFILE_REPLACE_EXISTING | MOVEFILE_WRITE_THROUGH)) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot replace with " + tmp);
  }
#else
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = os_error();
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot rename " + tmp + " over it (" + err + ")");
  }
#endif
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open (" + os_error() + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read failed");
  return std::move(ss).str();
}

}  // namespace handretarget
