#include "tests/grpc/wire.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace effort::test {

double max_abs_difference(const v1::Motion& a, const v1::Motion& b) {
  EXPECT_EQ(a.positions_size(), b.positions_size());
  double d = 0;
  for (int i = 0; i < std::min(a.positions_size(), b.positions_size()); ++i)
    d = std::max(d, std::abs(static_cast<double>(a.positions(i) - b.positions(i))));
  return d;
}

int send_to_loopback(int port, const std::string& request, int timeout_s) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{timeout_s, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::send(fd, request.data(), request.size(), 0) != static_cast<ssize_t>(request.size())) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void read_until(int fd, const std::string& until, std::string* got) {
  char buf[4096];
  for (ssize_t n; fd >= 0 && got->find(until) == std::string::npos && (n = ::recv(fd, buf, sizeof buf, 0)) > 0;)
    got->append(buf, static_cast<size_t>(n));
}

}  // namespace effort::test
