#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#ifndef NOMINMAX
#define NOMINMAX
#endif
#include <windows.h>
#include <psapi.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include "support/child_process.h"

namespace handretarget::test {

namespace {

std::wstring widen(const std::string& s) {
  if (s.empty()) return {};
  const int n = ::MultiByteToWideChar(CP_UTF8, 0, s.data(), static_cast<int>(s.size()), nullptr, 0);
  std::wstring w(static_cast<std::size_t>(n), L'\0');
  ::MultiByteToWideChar(CP_UTF8, 0, s.data(), static_cast<int>(s.size()), w.data(), n);
  return w;
}

// One argument quoted so that CommandLineToArgvW (and the C runtime) split it back unchanged:
// backslashes are literal except before a quote, where they and the quote are escaped.
std::wstring quote(const std::wstring& arg) {
  if (!arg.empty() && arg.find_first_of(L" \t\n\v\"") == std::wstring::npos) return arg;
  std::wstring q = L"\"";
  for (auto it = arg.begin();; ++it) {
    std::size_t backslashes = 0;
    while (it != arg.end() && *it == L'\\') {
      ++it;
      ++backslashes;
    }
    if (it == arg.end()) {
      q.append(backslashes * 2, L'\\');
      break;
    }
    q.append(*it == L'"' ? backslashes * 2 + 1 : backslashes, L'\\');
    q.push_back(*it);
  }
  q.push_back(L'"');
  return q;
}

void close_handle(HANDLE& h) {
  if (h != nullptr && h != INVALID_HANDLE_VALUE) ::CloseHandle(h);
  h = nullptr;
}

}  // namespace

struct ChildProcess::Impl {
  HANDLE process = nullptr;
  DWORD pid = 0;
  HANDLE out = nullptr, err = nullptr;
  bool exited = false;
};

ChildProcess::ChildProcess(const std::string& program, const std::vector<std::string>& args, long max_fds)
    : impl_(std::make_unique<Impl>()) {
  if (max_fds > 0) throw std::logic_error("ChildProcess: a descriptor limit is POSIX only");
  SECURITY_ATTRIBUTES inherit{sizeof inherit, nullptr, TRUE};
  HANDLE out_w = nullptr, err_w = nullptr;
  if (!::CreatePipe(&impl_->out, &out_w, &inherit, 0) || !::CreatePipe(&impl_->err, &err_w, &inherit, 0)) {
    throw std::runtime_error("CreatePipe failed");
  }
  ::SetHandleInformation(impl_->out, HANDLE_FLAG_INHERIT, 0);
  ::SetHandleInformation(impl_->err, HANDLE_FLAG_INHERIT, 0);
  HANDLE in = ::CreateFileW(L"NUL", GENERIC_READ, FILE_SHARE_READ | FILE_SHARE_WRITE, &inherit, OPEN_EXISTING, 0, nullptr);
  std::wstring command = quote(widen(program));
  for (const auto& a : args) command += L" " + quote(widen(a));
  STARTUPINFOW si{};
  si.cb = sizeof si;
  si.dwFlags = STARTF_USESTDHANDLES | STARTF_USESHOWWINDOW;
  si.wShowWindow = SW_HIDE;
  si.hStdInput = in;
  si.hStdOutput = out_w;
  si.hStdError = err_w;
  PROCESS_INFORMATION pi{};
  // A console of its own, so that a Ctrl+C sent to it reaches it alone. The pipes' write ends
  // are inherited; children are started one at a time, so no other child's end leaks in.
  const BOOL ok = ::CreateProcessW(nullptr, command.data(), nullptr, nullptr, TRUE, CREATE_NEW_CONSOLE, nullptr,
                                   nullptr, &si, &pi);
  const DWORD error = ::GetLastError();
  close_handle(out_w);
  close_handle(err_w);
  close_handle(in);
  if (!ok) {
    close_handle(impl_->out);
    close_handle(impl_->err);
    throw std::runtime_error("CreateProcessW failed for " + program + " (error " + std::to_string(error) + ")");
  }
  ::CloseHandle(pi.hThread);
  impl_->process = pi.hProcess;
  impl_->pid = pi.dwProcessId;
}

ChildProcess::~ChildProcess() {
  if (running()) {
    ::TerminateProcess(impl_->process, 137);
    ::WaitForSingleObject(impl_->process, 5000);
  }
  close_handle(impl_->process);
  close_handle(impl_->out);
  close_handle(impl_->err);
}

// Anonymous pipes have no overlapped reads, so this polls with PeekNamedPipe.
bool ChildProcess::read_some(Stream stream, std::string& out, TestClock::time_point deadline) {
  const HANDLE h = stream == Stream::kStdout ? impl_->out : impl_->err;
  for (;;) {
    DWORD available = 0;
    if (!::PeekNamedPipe(h, nullptr, 0, nullptr, &available, nullptr)) return false;  // broken: EOF
    if (available > 0) {
      char buf[4096];
      DWORD n = 0;
      if (!::ReadFile(h, buf, std::min<DWORD>(available, sizeof buf), &n, nullptr) || n == 0) return false;
      out.append(buf, n);
      if (out.find('\n') != std::string::npos) return true;
      continue;
    }
    if (TestClock::now() >= deadline) return true;
    ::Sleep(2);
  }
}

std::optional<int> ChildProcess::wait_exit(double timeout_s) {
  const DWORD ms = static_cast<DWORD>(std::max(0.0, timeout_s) * 1000.0);
  if (::WaitForSingleObject(impl_->process, ms) != WAIT_OBJECT_0) return std::nullopt;
  DWORD code = 0;
  ::GetExitCodeProcess(impl_->process, &code);
  impl_->exited = true;
  return static_cast<int>(code);
}

bool ChildProcess::running() const { return !impl_->exited && impl_->process != nullptr; }

namespace {

// The event goes to every process on the console, this one included while attached, so this
// process swallows Ctrl+C from the first one on. Not with SetConsoleCtrlHandler(nullptr, TRUE):
// children inherit that "ignore Ctrl+C" flag, and under Wine a child cannot clear it again.
BOOL WINAPI swallow_ctrl_c(DWORD event) { return event == CTRL_C_EVENT ? TRUE : FALSE; }

void send_ctrl_c(DWORD pid) {
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  static const bool registered = ::SetConsoleCtrlHandler(swallow_ctrl_c, TRUE) != 0;
  (void)registered;
  ::FreeConsole();
  if (!::AttachConsole(pid)) return;
  ::GenerateConsoleCtrlEvent(CTRL_C_EVENT, 0);
  ::FreeConsole();
}

}  // namespace

void ChildProcess::interrupt() { send_ctrl_c(impl_->pid); }
void ChildProcess::terminate() { send_ctrl_c(impl_->pid); }
// 137 = 128 + SIGKILL, the status a killed process has on POSIX.
void ChildProcess::kill() { ::TerminateProcess(impl_->process, 137); }
long ChildProcess::pid() const { return static_cast<long>(impl_->pid); }

bool running_under_wine() {
  const HMODULE ntdll = ::GetModuleHandleW(L"ntdll.dll");
  return ntdll != nullptr && ::GetProcAddress(ntdll, "wine_get_version") != nullptr;
}

int ChildProcess::handle_count() const {
  DWORD n = 0;
  // A running process always holds some handles; Wine answers 0 for another process's.
  return ::GetProcessHandleCount(impl_->process, &n) && n > 0 ? static_cast<int>(n) : -1;
}

long ChildProcess::rss_kib() const {
  PROCESS_MEMORY_COUNTERS c{};
  if (!::GetProcessMemoryInfo(impl_->process, &c, sizeof c)) return -1;
  return static_cast<long>(c.WorkingSetSize / 1024);
}

double ChildProcess::cpu_seconds() const {
  FILETIME created, ended, kernel, user;
  if (!::GetProcessTimes(impl_->process, &created, &ended, &kernel, &user)) return 0.0;
  const auto ticks = [](const FILETIME& t) {
    return (static_cast<unsigned long long>(t.dwHighDateTime) << 32) | t.dwLowDateTime;
  };
  return static_cast<double>(ticks(kernel) + ticks(user)) * 1e-7;  // 100 ns units
}

}  // namespace handretarget::test
