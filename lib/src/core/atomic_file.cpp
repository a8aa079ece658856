#include "handretarget/core/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "handretarget/core/errors.h"
#include "handretarget/core/paths.h"

#ifdef _WIN32
#include <io.h>
#include <system_error>
#include <windows.h>
#else
#include <fcntl.h>
#include <unistd.h>
#endif

namespace handretarget {

namespace {
std::string os_error() { return std::strerror(errno); }
void discard(const std::string& tmp) {
  std::error_code ignored;
  std::filesystem::remove(utf8_path(tmp), ignored);
}
#ifdef _WIN32
// The errno a Win32 error maps to (EIO if none), so that messages read as on Linux
// ("Permission denied", not "Access is denied.").
int errno_of(DWORD error) {
  const std::error_condition c = std::error_code(static_cast<int>(error), std::system_category()).default_error_condition();
  return c.category() == std::generic_category() ? c.value() : EIO;
}
#endif
}  // namespace

void write_file_atomically(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = open_file(tmp, "wb");
  if (f == nullptr) throw IoError(tmp + ": cannot create (" + os_error() + ")");
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  bool synced = std::fflush(f) == 0;
#ifdef _WIN32
  if (synced && !FlushFileBuffers(reinterpret_cast<HANDLE>(::_get_osfhandle(::_fileno(f))))) {
    errno = errno_of(GetLastError());
    synced = false;
  }
#else
  synced = synced && ::fsync(::fileno(f)) == 0;
#endif
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !synced || !closed) {
    discard(tmp);
    throw IoError(tmp + ": write failed (" + os_error() + ")");
  }
#ifdef _WIN32
  // rename() on Windows refuses to replace an existing file. WRITE_THROUGH: return only once the
  // move is on disk.
  if (!MoveFileExW(utf8_path(tmp).c_str(), utf8_path(path).c_str(), MOVEFILE_REPLACE_EXISTING | MOVEFILE_WRITE_THROUGH)) {
    const std::string err = std::strerror(errno_of(GetLastError()));
    discard(tmp);
    throw IoError(path + ": cannot rename " + tmp + " over it (" + err + ")");
  }
#else
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = os_error();
    discard(tmp);
    throw IoError(path + ": cannot rename " + tmp + " over it (" + err + ")");
  }
#endif
}

std::string read_file(const std::string& path) {
  std::ifstream in(utf8_path(path), std::ios::binary);
  if (!in) throw IoError(path + ": cannot open (" + os_error() + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read failed");
  return std::move(ss).str();
}

}  // namespace handretarget
