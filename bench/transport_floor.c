// The transport floor for the round-trip rows of bench/side_by_side.sh: a server that speaks
// the wire protocol's framing (16-byte requests, one 108-byte reply each, as a 3-finger model
// answers) with no model, no checks and no per-client state beyond a partial-frame count. One
// level-triggered epoll loop, one recv and at most one send per readable event. What a client
// measures against it is what loopback TCP, the scheduler and the client cost on this machine;
// handretarget-predict cannot go below it.
//
//   gcc -O2 -o transport_floor bench/transport_floor.c && ./transport_floor PORT
// Linux only; it runs until killed.
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

enum { kRequest = 16, kReply = 108, kMaxFd = 4096, kBatch = 64 };

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: transport_floor PORT\n");
    return 2;
  }
  const int one = 1;
  const int ls = socket(AF_INET, SOCK_STREAM, 0);
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((unsigned short)atoi(argv[1])),
                          .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
  if (bind(ls, (struct sockaddr*)&a, sizeof a) != 0 || listen(ls, 64) != 0) {
    perror("transport_floor: bind/listen");
    return 1;
  }
  const int ep = epoll_create1(0);
  struct epoll_event ev = {.events = EPOLLIN, .data.fd = ls}, ready[kBatch];
  epoll_ctl(ep, EPOLL_CTL_ADD, ls, &ev);
  static unsigned char partial[kMaxFd];  // bytes of an incomplete request, per descriptor
  static char in[kRequest * kBatch], out[kReply * kBatch];
  memset(out, 0, sizeof out);
  for (;;) {
    const int n = epoll_wait(ep, ready, kBatch, -1);
    for (int i = 0; i < n; ++i) {
      const int fd = ready[i].data.fd;
      if (fd == ls) {
        const int c = accept(ls, NULL, NULL);
        if (c < 0) continue;
        if (c >= kMaxFd) {
          close(c);
          continue;
        }
        setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        partial[c] = 0;
        struct epoll_event e = {.events = EPOLLIN, .data.fd = c};
        epoll_ctl(ep, EPOLL_CTL_ADD, c, &e);
        continue;
      }
      const ssize_t r = recv(fd, in, sizeof in, 0);
      if (r <= 0) {
        close(fd);
        continue;
      }
      const long frames = (partial[fd] + r) / kRequest;
      partial[fd] = (unsigned char)((partial[fd] + r) % kRequest);
      if (frames > 0) send(fd, out, (size_t)(kReply * frames), MSG_NOSIGNAL);
    }
  }
}
