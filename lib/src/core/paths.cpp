#include "handretarget/core/paths.h"

#include <string_view>

namespace handretarget {

// char8_t is UTF-8 by definition, so path(u8string) converts correctly on every platform
// (a no-op on POSIX).
std::filesystem::path utf8_path(const std::string& name) {
  return std::filesystem::path(std::u8string_view(reinterpret_cast<const char8_t*>(name.data()), name.size()));
}

std::string utf8_name(const std::filesystem::path& path) {
  const std::u8string s = path.u8string();
  return std::string(reinterpret_cast<const char*>(s.data()), s.size());
}

std::FILE* open_file(const std::string& name, const char* mode) {
#ifdef _WIN32
  const std::string_view m(mode);
  return ::_wfopen(utf8_path(name).c_str(), std::wstring(m.begin(), m.end()).c_str());
#else
  return std::fopen(name.c_str(), mode);
#endif
}

}  // namespace handretarget
