// The one-client transport floor of the round-trip rows (docs/performance.md, "Round trips"): a
// blocking server for one connection that reads 16-byte requests and answers each with N zero
// floats, with no model. With SPIN = 1 it polls recv(MSG_DONTWAIT) instead of sleeping in recv,
// as handretarget-predict's --busy-poll does. Timed with the PyTorch reference's rtt_client.c
// (the same blocking send/recv loop as handretarget-loadgen --clients 1), or with
// handretarget-loadgen --clients 1 itself.
//
//   gcc -O2 -o loopback_echo bench/loopback_echo.c && ./loopback_echo PORT 27 SPIN
//   rtt_client PORT 27 20000 1000 1          # or: handretarget-loadgen --port PORT --clients 1
// Linux only; it serves one connection and exits when the client closes it.
#define _GNU_SOURCE
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int main(int c, char** v) {
  if (c < 3) {
    fprintf(stderr, "usage: loopback_echo PORT NFLOATS [SPIN]\n");
    return 2;
  }
  int port = atoi(v[1]), n = atoi(v[2]), spin = c > 3 ? atoi(v[3]) : 0;
  if (n < 1 || n > 1024) {
    fprintf(stderr, "loopback_echo: NFLOATS must be 1..1024, got %s\n", v[2]);
    return 2;
  }
  int l = socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  setsockopt(l, SOL_SOCKET, SO_REUSEADDR, &one, 4);
  struct sockaddr_in a = {0};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(0x7f000001);
  bind(l, (void*)&a, sizeof a);
  listen(l, 4);
  int fd = accept(l, 0, 0);
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, 4);
  char buf[16];
  char out[4096] = {0};
  for (;;) {
    int got = 0;
    while (got < 16) {
      ssize_t k = recv(fd, buf + got, 16 - got, spin ? MSG_DONTWAIT : 0);
      if (k == 0) return 0;
      if (k < 0) {
        if (errno == EAGAIN) continue;
        return 1;
      }
      got += k;
    }
    send(fd, out, 4 * n, 0);
  }
}
