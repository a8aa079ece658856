#include "common/utf8_args.h"

#ifdef _WIN32
#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#include <windows.h>
#include <shellapi.h>
#endif

namespace handretarget::app {

#ifdef _WIN32
namespace {
std::string narrow(const wchar_t* w) {
  const int bytes = ::WideCharToMultiByte(CP_UTF8, 0, w, -1, nullptr, 0, nullptr, nullptr);
  if (bytes <= 1) return {};
  std::string s(static_cast<std::size_t>(bytes - 1), '\0');
  ::WideCharToMultiByte(CP_UTF8, 0, w, -1, s.data(), bytes, nullptr, nullptr);
  return s;
}
}  // namespace
#endif

Utf8Args::Utf8Args(int argc, char** argv) {
#ifdef _WIN32
  int n = 0;
  if (wchar_t** w = ::CommandLineToArgvW(::GetCommandLineW(), &n)) {
    for (int i = 0; i < n; ++i) args_.push_back(narrow(w[i]));
    ::LocalFree(w);
  }
  // The two parsers agree on the count for any command line the CRT split; if not, keep its view.
  if (static_cast<int>(args_.size()) != argc) args_.assign(argv, argv + argc);
  console_cp_ = ::GetConsoleOutputCP();  // 0 without a console (output to a pipe or file)
  if (console_cp_ != 0) ::SetConsoleOutputCP(CP_UTF8);
#else
  args_.assign(argv, argv + argc);
#endif
  for (auto& a : args_) pointers_.push_back(a.data());
  pointers_.push_back(nullptr);
}

Utf8Args::~Utf8Args() {
#ifdef _WIN32
  if (console_cp_ != 0) ::SetConsoleOutputCP(console_cp_);
#endif
}

}  // namespace handretarget::app
