// view --serve: a small HTTP/1.1 server for the page's files, on the loopback interface only
// (docs/viewer.md). A web page the user visits can make the browser send requests to it, so it
// is held to the glove server's standard (docs/reliability.md): the port is claimed exclusively,
// only requests addressed to the printed name and port are answered (DNS rebinding), and every
// connection is bounded in header lines, header bytes, body bytes and time.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>

namespace handretarget::app {

struct PageServerLimits {
  // The request line and headers together, and their line count: a browser sends 1-2 KiB in
  // about 15 lines; cookies set for 127.0.0.1 by other local servers can add a few KiB. Past
  // either, 431 and the connection is closed.
  std::size_t max_header_bytes = 32 * 1024;
  int max_header_lines = 100;
  // From the connection's start, or the end of the previous response, to the end of the next
  // request's headers. A client sending a header line a second is closed at this deadline.
  double request_timeout_s = 10.0;
  // A response whose client takes nothing for this long is abandoned.
  double send_timeout_s = 10.0;
  // Connections at once; one past it is closed at once. A browser opens at most 6 per host.
  int max_connections = 32;
};

// The files served, by name ("index.html"), read once before listening: the server answers
// GET and HEAD of "/NAME" (and "/" for index.html) from memory, so a request never reads
// the disk and a response costs no allocation of its size.
using PageFiles = std::map<std::string, std::shared_ptr<const std::string>>;

// Binds 127.0.0.1:port (0: a free one; a taken port is refused, never shared), calls on_listening
// with the bound port, then serves until the process is stopped. std::runtime_error naming the
// address on failure to listen.
void serve_page(const PageFiles& files, int port, const PageServerLimits& limits,
                const std::function<void(int port)>& on_listening);

}  // namespace handretarget::app
