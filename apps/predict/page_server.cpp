#include "page_server.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <asio.hpp>

#include "platform.h"

namespace handretarget::app {

namespace {

using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// After an error response the connection is half-closed and what the client still sends is read
// and dropped, at most this much for at most this long: closing with unread bytes would make
// the kernel send a reset, and the client could lose the response (nginx's lingering close).
constexpr std::size_t kLingerBytes = 64 * 1024;
constexpr double kLingerSeconds = 1.0;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string content_type(const std::string& name) {
  const auto ends = [&](std::string_view ext) {
    return name.size() >= ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  return "application/octet-stream";
}

struct Response {
  int status = 200;
  std::string reason = "OK";
  std::shared_ptr<const std::string> body;
  std::string type = "text/plain; charset=utf-8";
  std::string extra_headers;
  bool close = false;   // then the connection ends after it
  bool head = false;    // HEAD: the headers of the GET, no body
};

Response error(int status, std::string reason, const std::string& text) {
  Response r;
  r.status = status;
  r.reason = std::move(reason);
  r.body = std::make_shared<const std::string>(text + "\n");
  r.close = true;
  return r;
}

class PageServer;

// One client: reads one request's headers at a time (bounded in bytes, lines and time), answers
// it from memory, and either waits for the next request or closes. Kept alive by the pending
// asio operations' shared_ptrs.
class PageConnection : public std::enable_shared_from_this<PageConnection> {
 public:
  PageConnection(PageServer& server, tcp::socket socket);
  ~PageConnection();
  void start();

 private:
  void read_more();
  void on_read(const asio::error_code& ec, std::size_t n);
  // Answers every whole request in in_; reads on if none is whole.
  void process();
  Response respond(std::string_view head);
  Response answer(std::string_view head);
  void send(Response r);
  void write_more();
  void linger();
  void close();
  void arm_timer(Clock::time_point deadline);

  PageServer& server_;
  tcp::socket socket_;
  asio::steady_timer timer_;
  std::array<char, 8192> buf_{};
  std::string in_;
  std::string out_head_;
  std::shared_ptr<const std::string> out_body_;
  std::size_t sent_ = 0;
  bool close_after_ = false;
  std::size_t lingered_ = 0;
  bool reading_ = false;  // a read is outstanding
  enum class State { kReading, kWriting, kLingering, kClosed } state_ = State::kReading;
};

class PageServer {
 public:
  PageServer(const PageFiles& files, const PageServerLimits& limits)
      : files_(files), limits_(limits), io_(1), acceptor_(io_) {}

  int listen(int port) {
    const tcp::endpoint ep(asio::ip::address_v4::loopback(), static_cast<unsigned short>(port));
    const std::string where = "127.0.0.1:" + std::to_string(port);
    asio::error_code ec;
    acceptor_.open(ep.protocol(), ec);
    // SO_REUSEADDR on POSIX (Linux still refuses a second listener), SO_EXCLUSIVEADDRUSE on
    // Windows; never SO_REUSEPORT, which would let another process share the port.
    if (!ec) platform::claim_port(acceptor_, ec);
    if (ec) throw std::runtime_error("view --serve: cannot open a socket for " + where + ": " + platform::error_text(ec));
    acceptor_.bind(ep, ec);
    if (ec) {
      const std::string hint =
          ec == asio::error::address_in_use ? " (port in use: is another server running? pick another --port)" : "";
      throw std::runtime_error("view --serve: cannot listen on " + where + ": " + platform::error_text(ec) + hint);
    }
    acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) throw std::runtime_error("view --serve: cannot listen on " + where + ": " + platform::error_text(ec));
    port_ = acceptor_.local_endpoint().port();
    hosts_ = {"127.0.0.1:" + std::to_string(port_), "localhost:" + std::to_string(port_)};
    // A browser leaves the default port out of Host.
    if (port_ == 80) hosts_.insert(hosts_.end(), {"127.0.0.1", "localhost"});
    return port_;
  }

  void run() {
    accept();
    io_.run();
  }

  const PageServerLimits& limits() const { return limits_; }
  int port() const { return port_; }
  bool allowed_host(const std::string& host) const {
    return std::find(hosts_.begin(), hosts_.end(), lower(host)) != hosts_.end();
  }
  const std::shared_ptr<const std::string>* file(const std::string& name) const {
    const auto it = files_.find(name);
    return it == files_.end() ? nullptr : &it->second;
  }
  void joined() { ++connections_; }
  void left() { --connections_; }

 private:
  void accept() {
    acceptor_.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
      if (!ec) {
        // Past the limit the connection is closed at once: the client sees EOF, not a hang.
        if (connections_ < limits_.max_connections) std::make_shared<PageConnection>(*this, std::move(socket))->start();
        accept();
      } else if (ec != asio::error::operation_aborted) {
        // EMFILE and the like: try again shortly rather than spin.
        auto t = std::make_shared<asio::steady_timer>(io_, std::chrono::milliseconds(100));
        t->async_wait([this, t](const asio::error_code&) { accept(); });
      }
    });
  }

  const PageFiles& files_;
  PageServerLimits limits_;
  asio::io_context io_;
  tcp::acceptor acceptor_;
  int port_ = 0;
  std::vector<std::string> hosts_;
  int connections_ = 0;
};

PageConnection::PageConnection(PageServer& server, tcp::socket socket)
    : server_(server), socket_(std::move(socket)), timer_(socket_.get_executor()) {
  server_.joined();
}

PageConnection::~PageConnection() { server_.left(); }

void PageConnection::start() {
  asio::error_code ignored;
  socket_.set_option(tcp::no_delay(true), ignored);
  arm_timer(Clock::now() + seconds(server_.limits().request_timeout_s));
  read_more();
}

// One timer per connection; its deadline depends on the state: the request's headers, the
// next sign of progress while sending, the end of the lingering close.
void PageConnection::arm_timer(Clock::time_point deadline) {
  timer_.expires_at(deadline);
  timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
    // Re-armed since (the old wait is cancelled, or already queued with success).
    if (ec == asio::error::operation_aborted || self->timer_.expiry() > Clock::now()) return;
    switch (self->state_) {
      case State::kReading:
        // Between requests a connection just ends (a browser opens another); a request begun
        // and not finished is told why.
        if (self->in_.empty()) {
          self->close();
        } else {
          char text[96];
          std::snprintf(text, sizeof text, "the request's headers did not arrive within %g s",
                        self->server_.limits().request_timeout_s);
          self->send(error(408, "Request Timeout", text));
        }
        break;
      case State::kWriting:
      case State::kLingering:
        self->close();
        break;
      case State::kClosed:
        break;
    }
  });
}

void PageConnection::read_more() {
  if (reading_) return;
  reading_ = true;
  socket_.async_read_some(asio::buffer(buf_), [self = shared_from_this()](const asio::error_code& ec, std::size_t n) {
    self->reading_ = false;
    self->on_read(ec, n);
  });
}

void PageConnection::on_read(const asio::error_code& ec, std::size_t n) {
  if (state_ == State::kClosed) return;
  if (ec) {
    close();
    return;
  }
  // Bytes that arrived while the timeout's 408 is being sent: dropped (linger reads on).
  if (state_ == State::kWriting) return;
  if (state_ == State::kLingering) {
    lingered_ += n;
    if (lingered_ >= kLingerBytes) {
      close();
    } else {
      read_more();
    }
    return;
  }
  in_.append(buf_.data(), n);
  process();
}

void PageConnection::process() {
  // The end of the headers: an empty line (CRLF CRLF, or bare LFs).
  std::size_t end = std::string::npos, body = 0;
  for (std::size_t i = in_.find('\n'); i != std::string::npos; i = in_.find('\n', i + 1)) {
    if (i + 1 < in_.size() && in_[i + 1] == '\n') {
      end = i + 1;
      body = i + 2;
      break;
    }
    if (i + 2 < in_.size() && in_[i + 1] == '\r' && in_[i + 2] == '\n') {
      end = i + 1;
      body = i + 3;
      break;
    }
  }
  const PageServerLimits& lim = server_.limits();
  if (end == std::string::npos || end > lim.max_header_bytes) {
    const auto lines = std::count(in_.begin(), in_.begin() + static_cast<std::ptrdiff_t>(std::min(in_.size(), end)), '\n');
    if (in_.size() > lim.max_header_bytes || lines > lim.max_header_lines) {
      send(error(431, "Request Header Fields Too Large",
                 "the request line and headers are limited to " + std::to_string(lim.max_header_bytes) + " bytes and " +
                     std::to_string(lim.max_header_lines) + " lines"));
      return;
    }
    read_more();
    return;
  }
  const std::string head = in_.substr(0, end);
  in_.erase(0, body);
  send(respond(head));
}

Response PageConnection::respond(std::string_view head) {
  const std::string_view method = head.substr(0, head.find(' '));
  Response r = answer(head);
  r.head = method == "HEAD";
  return r;
}

Response PageConnection::answer(std::string_view head) {
  const PageServerLimits& lim = server_.limits();
  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start < head.size();) {
    std::size_t nl = head.find('\n', start);
    if (nl == std::string_view::npos) nl = head.size();
    std::string_view line = head.substr(start, nl - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = nl + 1;
  }
  if (static_cast<int>(lines.size()) > lim.max_header_lines) {
    return error(431, "Request Header Fields Too Large",
                 "the request line and headers are limited to " + std::to_string(lim.max_header_lines) + " lines");
  }
  // The request line: METHOD SP target SP HTTP/1.x
  const std::string_view rl = lines.empty() ? std::string_view() : lines[0];
  const std::size_t s1 = rl.find(' '), s2 = s1 == std::string_view::npos ? s1 : rl.find(' ', s1 + 1);
  if (s2 == std::string_view::npos || rl.find(' ', s2 + 1) != std::string_view::npos) {
    return error(400, "Bad Request", "malformed request line");
  }
  const std::string_view method = rl.substr(0, s1), target = rl.substr(s1 + 1, s2 - s1 - 1),
                         version = rl.substr(s2 + 1);
  if (version != "HTTP/1.1" && version != "HTTP/1.0") return error(400, "Bad Request", "not HTTP/1.0 or HTTP/1.1");

  std::vector<std::string> hosts;
  std::string connection, fetch_site;
  bool has_body = false;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string_view line = lines[i];
    const std::size_t colon = line.find(':');
    // A folded line (leading whitespace) or a name with spaces is refused, as RFC 9112 allows.
    if (colon == 0 || colon == std::string_view::npos || line.front() == ' ' || line.front() == '\t' ||
        line.substr(0, colon).find_first_of(" \t") != std::string_view::npos) {
      return error(400, "Bad Request", "malformed header line");
    }
    const std::string name = lower(line.substr(0, colon));
    const std::string_view value = trim(line.substr(colon + 1));
    if (name == "host") hosts.emplace_back(value);
    if (name == "connection") connection = lower(value);
    if (name == "sec-fetch-site") fetch_site = lower(value);
    if (name == "transfer-encoding" || (name == "content-length" && value != "0")) has_body = true;
  }
  // Other methods are refused before anything else: their bodies are never read.
  if (method != "GET" && method != "HEAD") {
    Response r = error(405, "Method Not Allowed", "only GET and HEAD are served");
    r.extra_headers = "Allow: GET, HEAD\r\n";
    return r;
  }
  if (has_body) return error(413, "Content Too Large", "a GET or HEAD request has no body here");
  // DNS rebinding: a page whose name now resolves to 127.0.0.1 sends its own name as Host.
  if (hosts.size() != 1 || !server_.allowed_host(hosts[0])) {
    return error(403, "Forbidden",
                 "this server answers only requests for 127.0.0.1:" + std::to_string(server_.port()) +
                     " or localhost:" + std::to_string(server_.port()));
  }
  // A request another site's page makes the browser send (a <script src> of data.js): browsers
  // that send Sec-Fetch-Site say so, and such requests are refused.
  if (!fetch_site.empty() && fetch_site != "same-origin" && fetch_site != "none") {
    return error(403, "Forbidden", "requests made by other sites' pages are not served");
  }
  std::string_view path = target.substr(0, target.find_first_of("?#"));
  if (path == "/") path = "/index.html";
  const std::shared_ptr<const std::string>* body =
      path.size() > 1 && path[0] == '/' ? server_.file(std::string(path.substr(1))) : nullptr;
  Response r;
  if (body == nullptr) {
    r = error(404, "Not Found", "not found");
  } else {
    r.body = *body;
    r.type = content_type(std::string(path.substr(1)));
  }
  r.close = version == "HTTP/1.0" || connection == "close";
  return r;
}

void PageConnection::send(Response r) {
  state_ = State::kWriting;
  const std::size_t length = r.body ? r.body->size() : 0;
  out_head_ = "HTTP/1.1 " + std::to_string(r.status) + " " + r.reason + "\r\nContent-Type: " + r.type +
              "\r\nContent-Length: " + std::to_string(length) +
              "\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n"
              "Cross-Origin-Resource-Policy: same-origin\r\n" +
              r.extra_headers + (r.close ? "Connection: close\r\n" : "") + "\r\n";
  out_body_ = r.head ? nullptr : r.body;
  sent_ = 0;
  close_after_ = r.close;
  arm_timer(Clock::now() + seconds(server_.limits().send_timeout_s));
  write_more();
}

void PageConnection::write_more() {
  const std::size_t head = out_head_.size(), total = head + (out_body_ ? out_body_->size() : 0);
  if (sent_ == total) {
    out_body_.reset();
    if (close_after_) {
      linger();
      return;
    }
    state_ = State::kReading;
    arm_timer(Clock::now() + seconds(server_.limits().request_timeout_s));
    process();  // a pipelined request may be whole already
    return;
  }
  std::array<asio::const_buffer, 2> bufs;
  if (sent_ < head) {
    bufs = {asio::buffer(out_head_.data() + sent_, head - sent_),
            out_body_ ? asio::buffer(*out_body_) : asio::const_buffer()};
  } else {
    bufs = {asio::buffer(out_body_->data() + (sent_ - head), total - sent_), asio::const_buffer()};
  }
  socket_.async_write_some(bufs, [self = shared_from_this()](const asio::error_code& ec, std::size_t n) {
    if (self->state_ == State::kClosed) return;
    if (ec) {
      self->close();
      return;
    }
    self->sent_ += n;
    self->arm_timer(Clock::now() + seconds(self->server_.limits().send_timeout_s));
    self->write_more();
  });
}

void PageConnection::linger() {
  state_ = State::kLingering;
  in_.clear();
  in_.shrink_to_fit();
  asio::error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_send, ignored);
  arm_timer(Clock::now() + seconds(kLingerSeconds));
  read_more();
}

void PageConnection::close() {
  if (state_ == State::kClosed) return;
  state_ = State::kClosed;
  asio::error_code ignored;
  timer_.cancel();
  socket_.close(ignored);
}

}  // namespace

void serve_page(const PageFiles& files, int port, const PageServerLimits& limits,
                const std::function<void(int port)>& on_listening) {
  platform::prepare_process(limits.max_connections);
  PageServer server(files, limits);
  on_listening(server.listen(port));
  server.run();
}

}  // namespace handretarget::app
