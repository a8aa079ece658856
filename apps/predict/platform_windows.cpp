// The server's Windows side (platform.h): console control events, SO_EXCLUSIVEADDRUSE, socket
// errors in Linux's words. asio itself uses Winsock (ws2_32, mswsock) and an I/O completion port.
#include <csignal>
#include <mutex>

#include "platform.h"

#include <windows.h>

namespace handretarget::app::platform {

int io_concurrency_hint() { return 1; }

void prepare_process(int) {}

namespace {

// The console control handler is process-wide: one StopRequests at a time registers with it.
std::mutex g_mutex;
asio::io_context* g_io = nullptr;
std::function<void(int)>* g_on_stop = nullptr;
bool* g_cancelled = nullptr;

BOOL WINAPI on_console_event(DWORD event) {
  int sig = SIGTERM;
  if (event == CTRL_C_EVENT) sig = SIGINT;
  if (event == CTRL_BREAK_EVENT) sig = SIGBREAK;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_io == nullptr) return FALSE;  // not serving: the default handler ends the process
    asio::post(*g_io, [on_stop = g_on_stop, cancelled = g_cancelled, sig] {
      if (!*cancelled) (*on_stop)(sig);
    });
  }
  if (event == CTRL_CLOSE_EVENT || event == CTRL_LOGOFF_EVENT || event == CTRL_SHUTDOWN_EVENT) {
    // Returning lets Windows end the process now; waiting lets the loop drain, and main() then
    // returns 0, which ends the process (this thread with it). Windows gives up after ~5 s.
    ::Sleep(INFINITE);
  }
  return TRUE;
}

}  // namespace

struct StopRequests::Impl {
  std::function<void(int)> on_stop;
  bool cancelled = false;  // read and written on the loop's thread only
};

StopRequests::StopRequests(asio::io_context& io, std::function<void(int)> on_stop)
    : impl_(std::make_unique<Impl>()) {
  impl_->on_stop = std::move(on_stop);
  std::lock_guard<std::mutex> lock(g_mutex);
  g_io = &io;
  g_on_stop = &impl_->on_stop;
  g_cancelled = &impl_->cancelled;
  // A process started in a new process group (CREATE_NEW_PROCESS_GROUP) ignores Ctrl+C until
  // it asks for it again.
  ::SetConsoleCtrlHandler(nullptr, FALSE);
  ::SetConsoleCtrlHandler(on_console_event, TRUE);
}

StopRequests::~StopRequests() {
  std::lock_guard<std::mutex> lock(g_mutex);
  ::SetConsoleCtrlHandler(on_console_event, FALSE);
  g_io = nullptr;
  g_on_stop = nullptr;
  g_cancelled = nullptr;
}

// A posted stop that arrives after this is dropped; the handler stays registered until the
// destructor so that a late Ctrl+C still does not kill the process mid-way through main()'s
// summary line.
void StopRequests::cancel() { impl_->cancelled = true; }

void claim_port(asio::ip::tcp::acceptor& acceptor, asio::error_code& ec) {
  using exclusive_address_use = asio::detail::socket_option::boolean<SOL_SOCKET, SO_EXCLUSIVEADDRUSE>;
  acceptor.set_option(exclusive_address_use(true), ec);
}

std::string error_text(const asio::error_code& ec) {
  // Winsock's own texts ("Only one usage of each socket address (protocol/network
  // address/port) is normally permitted.") say the same less plainly than Linux's.
  if (ec == asio::error::address_in_use) return "Address already in use";
  if (ec == asio::error::access_denied) return "Permission denied";
  if (ec == asio::error::address_family_not_supported) return "Address family not supported by protocol";
  if (ec.category() == asio::system_category() && ec.value() == WSAEADDRNOTAVAIL) return "Cannot assign requested address";
  return ec.message();
}

DescriptorReserve::DescriptorReserve() = default;
DescriptorReserve::~DescriptorReserve() = default;
bool DescriptorReserve::out_of_descriptors(const asio::error_code&) { return false; }
std::uint64_t DescriptorReserve::shed(asio::ip::tcp::acceptor&) { return 0; }

}  // namespace handretarget::app::platform
