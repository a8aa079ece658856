#include "handretarget/core/file_io.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>

#include "handretarget/core/errors.h"

#ifdef _WIN32
#ifndef NOMINMAX
#define NOMINMAX  // windows.h's min/max macros would break std::min
#endif
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace handretarget {

namespace {

// Directory part (with its trailing separator, or empty) and file name of path.
std::pair<std::string, std::string> split_path(const std::string& path) {
#ifdef _WIN32
  const std::size_t slash = path.find_last_of("/\\:");
#else
  const std::size_t slash = path.rfind('/');
#endif
  if (slash == std::string::npos) return {std::string(), path};
  return {path.substr(0, slash + 1), path.substr(slash + 1)};
}

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A name nobody else is likely to pick: exclusive creation makes it safe even if they do,
// the randomness only keeps retries rare and names unpredictable.
std::string temporary_name(const std::string& path, unsigned long pid) {
  static std::atomic<std::uint64_t> counter{0};
  const auto now = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const std::uint64_t r = splitmix64(now ^ (std::uint64_t{pid} << 32) ^ splitmix64(counter.fetch_add(1)));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(r));
  const auto [dir, name] = split_path(path);
  return dir + "." + name + ".tmp-" + std::to_string(pid) + "-" + hex;
}

constexpr int kCreateAttempts = 16;
constexpr std::size_t kReadChunk = 1 << 20;

#ifdef _WIN32

std::wstring widen(const std::string& s) {
  if (s.empty()) return std::wstring();
  const int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, s.data(), static_cast<int>(s.size()), nullptr, 0);
  if (n <= 0) throw IoError(s + ": not a valid UTF-8 path");
  std::wstring w(static_cast<std::size_t>(n), L'\0');
  MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, s.data(), static_cast<int>(s.size()), w.data(), n);
  return w;
}

// In Linux's words where the error has a POSIX counterpart ("Permission denied", not "Access is
// denied."), so that a message reads the same on both systems; the system's own text otherwise.
std::string os_error(DWORD code) {
  const std::error_condition c = std::error_code(static_cast<int>(code), std::system_category()).default_error_condition();
  if (c.category() == std::generic_category()) return std::strerror(c.value());
  char buf[512];
  DWORD n = FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, nullptr, code, 0, buf,
                           sizeof buf, nullptr);
  while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r' || buf[n - 1] == '.')) --n;
  return n > 0 ? std::string(buf, n) : "error " + std::to_string(code);
}

// Removes the temporary unless released: every exit from the writer, thrown or not, is covered.
struct Temporary {
  std::wstring path;
  HANDLE handle = INVALID_HANDLE_VALUE;
  bool keep = false;
  ~Temporary() {
    if (handle != INVALID_HANDLE_VALUE) CloseHandle(handle);
    if (!keep && !path.empty()) DeleteFileW(path.c_str());
  }
};

#else

std::string os_error(int code) { return std::strerror(code); }

struct Temporary {
  std::string path;
  int fd = -1;
  bool keep = false;
  ~Temporary() {
    if (fd >= 0) ::close(fd);
    if (!keep && !path.empty()) ::unlink(path.c_str());
  }
};

// Makes the rename itself durable; best effort (not every file system can sync a directory).
void sync_directory(const std::string& path) {
  const std::string dir = split_path(path).first;
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

#endif

}  // namespace

namespace {

// "1 MiB (1048576 bytes)", "1000 bytes".
std::string size_text(std::uint64_t n) {
  const auto unit = [&](std::uint64_t u, const char* name) { return std::to_string(n / u) + " " + name; };
  std::string s;
  if (n >= (1ull << 30) && n % (1ull << 30) == 0) s = unit(1ull << 30, "GiB");
  else if (n >= (1ull << 20) && n % (1ull << 20) == 0) s = unit(1ull << 20, "MiB");
  else if (n >= (1ull << 10) && n % (1ull << 10) == 0) s = unit(1ull << 10, "KiB");
  return s.empty() ? std::to_string(n) + " bytes" : s + " (" + std::to_string(n) + " bytes)";
}

void refuse_non_regular(const std::string& path) {
  if (const std::string kind = non_regular_kind(path); !kind.empty()) {
    throw IoError(path + ": is " + kind + ", not a regular file; refusing to replace it");
  }
}

}  // namespace

std::string read_file(const std::string& path) {
  return read_file(path, ReadLimit{"a file", std::numeric_limits<std::uint64_t>::max(), 0});
}

std::string read_file(const std::string& path, const ReadLimit& limit) {
  FileReader reader(path);
  std::string data;
  std::uint64_t line = 1, line_bytes = 0;
  for (;;) {
    const std::size_t before = data.size();
    // One byte past the limit is enough to know it is exceeded.
    const std::uint64_t room = limit.max_bytes - std::min<std::uint64_t>(limit.max_bytes, before);
    const std::uint64_t want = std::min<std::uint64_t>(kReadChunk, room == std::numeric_limits<std::uint64_t>::max() ? room : room + 1);
    const std::size_t got = reader.read(data, want);
    if (limit.max_line_bytes > 0) {
      const char* p = data.data() + before;
      const char* const end = data.data() + data.size();
      while (p < end) {
        const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        line_bytes += static_cast<std::uint64_t>((nl != nullptr ? nl : end) - p);
        if (line_bytes > limit.max_line_bytes) {
          throw IoError(path + ": line " + std::to_string(line) + " is longer than " + size_text(limit.max_line_bytes) +
                        ", the limit for a line of " + limit.what);
        }
        if (nl == nullptr) break;
        ++line;
        line_bytes = 0;
        p = nl + 1;
      }
    }
    if (data.size() > limit.max_bytes) {
      throw IoError(path + ": more than " + size_text(limit.max_bytes) + ", the limit for " + limit.what);
    }
    if (got < want) return data;
  }
}

std::string temporary_prefix(const std::string& path) {
  std::string prefix(1, '.');  // not "." + name: GCC 12's -Wrestrict false positive (bug 105329)
  prefix += split_path(path).second;
  prefix += ".tmp-";
  return prefix;
}

#ifdef _WIN32

FileReader::FileReader(const std::string& path) : path_(path) {
  const std::wstring wpath = widen(path);
  const DWORD attributes = GetFileAttributesW(wpath.c_str());
  if (attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY)) {
    throw IoError(path + ": is a directory, not a file");
  }
  std::FILE* f = _wfopen(wpath.c_str(), L"rb");
  if (f == nullptr) throw IoError(path + ": cannot open (" + std::strerror(errno) + ")");
  handle_ = f;
}

FileReader::~FileReader() {
  if (handle_ != nullptr) std::fclose(static_cast<std::FILE*>(handle_));
}

std::size_t FileReader::read(std::string& out, std::uint64_t n) {
  std::size_t total = 0;
  while (n > 0) {
    const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(n, kReadChunk));
    const std::size_t at = out.size();
    out.resize(at + chunk);
    const std::size_t got = std::fread(out.data() + at, 1, chunk, static_cast<std::FILE*>(handle_));
    out.resize(at + got);
    total += got;
    n -= got;
    if (got < chunk) {
      if (std::ferror(static_cast<std::FILE*>(handle_)) != 0) {
        throw IoError(path_ + ": read failed (" + std::strerror(errno) + ")");
      }
      break;
    }
  }
  return total;
}

std::string non_regular_kind(const std::string& path) {
  const DWORD attributes = GetFileAttributesW(widen(path).c_str());
  if (attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY)) return "a directory";
  return std::string();
}

void write_file_atomically(const std::string& path, std::string_view bytes) {
  const std::wstring wpath = widen(path);
  refuse_non_regular(path);
  Temporary tmp;
  std::string tmp_name;
  for (int attempt = 0; tmp.handle == INVALID_HANDLE_VALUE; ++attempt) {
    tmp_name = temporary_name(path, GetCurrentProcessId());
    tmp.path = widen(tmp_name);
    tmp.handle = CreateFileW(tmp.path.c_str(), GENERIC_WRITE, 0, nullptr, CREATE_NEW, FILE_ATTRIBUTE_NORMAL, nullptr);
    if (tmp.handle == INVALID_HANDLE_VALUE) {
      const DWORD err = GetLastError();
      tmp.path.clear();  // not ours: never delete it
      if ((err != ERROR_FILE_EXISTS && err != ERROR_ALREADY_EXISTS) || attempt + 1 >= kCreateAttempts) {
        throw IoError(path + ": cannot create a temporary file " + tmp_name + " beside it (" + os_error(err) + ")");
      }
    }
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const DWORD chunk = static_cast<DWORD>(std::min<std::size_t>(bytes.size() - done, 1u << 30));
    DWORD wrote = 0;
    if (!WriteFile(tmp.handle, bytes.data() + done, chunk, &wrote, nullptr) || wrote == 0) {
      throw IoError(path + ": writing " + tmp_name + " failed (" + os_error(GetLastError()) + ")");
    }
    done += wrote;
  }
  if (!FlushFileBuffers(tmp.handle)) {
    throw IoError(path + ": flushing " + tmp_name + " failed (" + os_error(GetLastError()) + ")");
  }
  const HANDLE h = tmp.handle;
  tmp.handle = INVALID_HANDLE_VALUE;
  if (!CloseHandle(h)) throw IoError(path + ": closing " + tmp_name + " failed (" + os_error(GetLastError()) + ")");
  refuse_non_regular(path);
  // Windows refuses to replace a file another process or thread is replacing or has open
  // without FILE_SHARE_DELETE (ERROR_ACCESS_DENIED / ERROR_SHARING_VIOLATION): such a moment
  // passes, so retry for about a second before giving up.
  for (int attempt = 0;; ++attempt) {
    if (MoveFileExW(tmp.path.c_str(), wpath.c_str(), MOVEFILE_REPLACE_EXISTING | MOVEFILE_WRITE_THROUGH)) break;
    const DWORD err = GetLastError();
    const DWORD attributes = GetFileAttributesW(wpath.c_str());
    if (attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY)) {
      throw IoError(path + ": is a directory; cannot replace it with a file");  // Linux's EISDIR message
    }
    if ((err != ERROR_ACCESS_DENIED && err != ERROR_SHARING_VIOLATION) || attempt >= 100) {
      throw IoError(path + ": cannot rename " + tmp_name + " over it (" + os_error(err) + ")");
    }
    Sleep(10);
  }
  tmp.keep = true;
}

std::string directory_write_error(const std::string& dir) {
  std::string base = dir;
  if (!base.empty() && base.back() != '/' && base.back() != '\\') base += '\\';
  Temporary probe;
  const std::string name = temporary_name(base + "write-probe", GetCurrentProcessId());
  probe.path = widen(name);
  probe.handle = CreateFileW(probe.path.c_str(), GENERIC_WRITE, 0, nullptr, CREATE_NEW, FILE_ATTRIBUTE_NORMAL, nullptr);
  if (probe.handle == INVALID_HANDLE_VALUE) {
    probe.path.clear();
    return os_error(GetLastError());
  }
  return std::string();
}

#else

FileReader::FileReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw IoError(path + ": cannot open (" + os_error(errno) + ")");
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw IoError(path + ": is a directory, not a file");
  }
}

FileReader::~FileReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t FileReader::read(std::string& out, std::uint64_t n) {
  std::size_t total = 0;
  while (n > 0) {
    const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(n, kReadChunk));
    const std::size_t at = out.size();
    out.resize(at + chunk);
    const ssize_t got = ::read(fd_, out.data() + at, chunk);
    out.resize(at + static_cast<std::size_t>(std::max<ssize_t>(got, 0)));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw IoError(path_ + ": read failed (" + os_error(errno) + ")");
    }
    if (got == 0) break;
    total += static_cast<std::size_t>(got);
    n -= static_cast<std::uint64_t>(got);
  }
  return total;
}

std::string non_regular_kind(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return std::string();
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

void write_file_atomically(const std::string& path, std::string_view bytes) {
  refuse_non_regular(path);
  Temporary tmp;
  for (int attempt = 0; tmp.fd < 0; ++attempt) {
    tmp.path = temporary_name(path, static_cast<unsigned long>(::getpid()));
    // 0666 as fopen would: the umask decides, so the result has the usual permissions.
    tmp.fd = ::open(tmp.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (tmp.fd < 0) {
      const int err = errno;
      const std::string name = tmp.path;
      tmp.path.clear();  // not ours: never unlink it
      if (err != EEXIST || attempt + 1 >= kCreateAttempts) {
        throw IoError(path + ": cannot create a temporary file " + name + " beside it (" + os_error(err) + ")");
      }
    }
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(tmp.fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw IoError(path + ": writing " + tmp.path + " failed (" + os_error(n < 0 ? errno : EIO) + ")");
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(tmp.fd) != 0) throw IoError(path + ": flushing " + tmp.path + " failed (" + os_error(errno) + ")");
  const int fd = tmp.fd;
  tmp.fd = -1;
  // close() can report a deferred write error (NFS): the data may not be there.
  if (::close(fd) != 0) throw IoError(path + ": closing " + tmp.path + " failed (" + os_error(errno) + ")");
  // Again: one may have appeared while the temporary was written (rename(2) would replace it).
  refuse_non_regular(path);
  if (::rename(tmp.path.c_str(), path.c_str()) != 0) {
    const int err = errno;
    if (err == EISDIR) throw IoError(path + ": is a directory; cannot replace it with a file");
    throw IoError(path + ": cannot rename " + tmp.path + " over it (" + os_error(err) + ")");
  }
  tmp.keep = true;
  sync_directory(path);
}

std::string directory_write_error(const std::string& dir) {
  const std::string base = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  Temporary probe;
  probe.path = temporary_name(base + "write-probe", static_cast<unsigned long>(::getpid()));
  probe.fd = ::open(probe.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (probe.fd < 0) {
    const int err = errno;
    probe.path.clear();
    return os_error(err);
  }
  return std::string();
}

#endif

}  // namespace handretarget
