#include "handretarget/core/new_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "handretarget/core/errors.h"

#ifdef _WIN32
#ifndef NOMINMAX
#define NOMINMAX
#endif
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <fcntl.h>
#include <unistd.h>
#endif

namespace handretarget {

#ifdef _WIN32

namespace {

std::wstring widen(const std::string& s) {
  if (s.empty()) return std::wstring();
  const int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, s.data(), static_cast<int>(s.size()), nullptr, 0);
  if (n <= 0) throw IoError(s + ": not a valid UTF-8 path");
  std::wstring w(static_cast<std::size_t>(n), L'\0');
  MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, s.data(), static_cast<int>(s.size()), w.data(), n);
  return w;
}

std::string os_error(DWORD code) {
  const std::error_condition c = std::error_code(static_cast<int>(code), std::system_category()).default_error_condition();
  if (c.category() == std::generic_category()) return std::strerror(c.value());
  return "error " + std::to_string(code);
}

}  // namespace

NewFile::NewFile(const std::string& path) : path_(path) {
  HANDLE h = CreateFileW(widen(path).c_str(), GENERIC_WRITE, FILE_SHARE_READ, nullptr, CREATE_NEW,
                         FILE_ATTRIBUTE_NORMAL, nullptr);
  if (h == INVALID_HANDLE_VALUE) {
    const DWORD err = GetLastError();
    if (err == ERROR_FILE_EXISTS || err == ERROR_ALREADY_EXISTS) {
      throw IoError(path + ": already exists; an existing file is never overwritten");
    }
    throw IoError(path + ": cannot create (" + os_error(err) + ")");
  }
  handle_ = h;
}

NewFile::~NewFile() {
  if (handle_) CloseHandle(static_cast<HANDLE>(handle_));
}

void NewFile::append(std::string_view bytes) {
  while (!bytes.empty()) {
    const DWORD chunk = static_cast<DWORD>(std::min<std::size_t>(bytes.size(), 1u << 30));
    DWORD n = 0;
    if (!WriteFile(static_cast<HANDLE>(handle_), bytes.data(), chunk, &n, nullptr) || n == 0) {
      throw IoError(path_ + ": write failed (" + os_error(GetLastError()) + ")");
    }
    bytes.remove_prefix(n);
  }
}

#else

NewFile::NewFile(const std::string& path) : path_(path) {
  // O_EXCL also refuses a symlink, dangling or not: nothing that exists is written through.
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_APPEND, 0666);
  if (fd_ < 0) {
    const int err = errno;
    if (err == EEXIST) throw IoError(path + ": already exists; an existing file is never overwritten");
    throw IoError(path + ": cannot create (" + std::strerror(err) + ")");
  }
}

NewFile::~NewFile() {
  if (fd_ >= 0) ::close(fd_);
}

void NewFile::append(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw IoError(path_ + ": write failed (" + std::strerror(n < 0 ? errno : EIO) + ")");
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

#endif

}  // namespace handretarget
