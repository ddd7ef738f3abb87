#include "services/http_connection.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <type_traits>

namespace effort {
namespace {

using Clock = std::chrono::steady_clock;

thread_local std::shared_ptr<HttpConnection> t_connection;

/// Sets the calling thread's connection for the request served on it.
struct ConnectionScope {
  explicit ConnectionScope(std::shared_ptr<HttpConnection> c) { t_connection = std::move(c); }
  ~ConnectionScope() { t_connection.reset(); }
};

/// How long a socket may wait: reads until the request's deadline (and at most the per-read
/// timeout each), writes the per-write timeout each.
struct SocketClock {
  int fd;
  Clock::time_point read_deadline;
  std::chrono::milliseconds read_each, write_each;

  /// Waits until `events` are ready on the socket; false on a timeout, the deadline or an error.
  bool wait(short events) const {
    std::chrono::milliseconds limit = write_each;
    if (events & POLLIN) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(read_deadline - Clock::now());
      limit = std::min(read_each, left);
      if (limit.count() <= 0) return false;
    }
    pollfd p{fd, events, 0};
    int n;
    do n = ::poll(&p, 1, static_cast<int>(limit.count()));
    while (n < 0 && errno == EINTR);
    return n > 0 && (p.revents & (events | POLLHUP | POLLERR));
  }
};

std::chrono::milliseconds ms_of(time_t sec, time_t usec) { return std::chrono::milliseconds(sec * 1000 + usec / 1000); }

void address_of(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  const int r = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
                     : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (r != 0) return;
  char host[NI_MAXHOST], serv[NI_MAXSERV];
  if (::getnameinfo(reinterpret_cast<sockaddr*>(&a), len, host, sizeof host, serv, sizeof serv,
                    NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(serv);
  }
}

/// The stream httplib reads a request from and writes its answer to. A small read buffer, as
/// httplib's own socket stream has: its header reader asks for one byte at a time.
class ConnectionStream : public httplib::Stream {
 public:
  explicit ConnectionStream(SocketClock clock, SSL* tls = nullptr) : clock_(clock), tls_(tls) {}

  bool is_readable() const override { return buffered() > 0 || (tls_ && SSL_pending(tls_) > 0) || clock_.wait(POLLIN); }
  bool is_writable() const override { return clock_.wait(POLLOUT); }

  ssize_t read(char* ptr, size_t size) override {
    if (buffered() == 0) {
      const ssize_t n = size < sizeof buffer_ ? receive(buffer_, sizeof buffer_) : receive(ptr, size);
      if (n <= 0 || size >= sizeof buffer_) return n;
      begin_ = 0, end_ = static_cast<size_t>(n);
    }
    const size_t n = std::min(size, buffered());
    std::copy(buffer_ + begin_, buffer_ + begin_ + n, ptr);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    for (;;) {
      if (tls_) {
        const int n = SSL_write(tls_, ptr, static_cast<int>(std::min<size_t>(size, 1 << 30)));
        if (n > 0) return n;
        const int e = SSL_get_error(tls_, n);
        if (!(e == SSL_ERROR_WANT_WRITE || e == SSL_ERROR_WANT_READ) || !clock_.wait(POLLOUT)) return -1;
      } else {
        const ssize_t n = ::send(clock_.fd, ptr, size, MSG_NOSIGNAL);
        if (n >= 0) return n;
        if (!(errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) || !clock_.wait(POLLOUT)) return -1;
      }
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { address_of(clock_.fd, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address_of(clock_.fd, false, ip, port); }
  socket_t socket() const override { return clock_.fd; }

 private:
  size_t buffered() const { return end_ - begin_; }

  /// Some bytes (> 0), 0 at the end of the stream, -1 on an error or when the read deadline passed.
  ssize_t receive(char* ptr, size_t size) {
    for (;;) {
      if (tls_) {
        const int n = SSL_read(tls_, ptr, static_cast<int>(std::min<size_t>(size, 1 << 30)));
        if (n > 0) return n;
        const int e = SSL_get_error(tls_, n);
        if (e == SSL_ERROR_ZERO_RETURN) return 0;
        if (e == SSL_ERROR_WANT_READ ? !clock_.wait(POLLIN) : e == SSL_ERROR_WANT_WRITE ? !clock_.wait(POLLOUT) : true)
          return -1;
      } else {
        const ssize_t n = ::recv(clock_.fd, ptr, size, 0);
        if (n >= 0) return n;
        if (!(errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) || !clock_.wait(POLLIN)) return -1;
      }
    }
  }

  SocketClock clock_;
  SSL* tls_;
  char buffer_[4096];
  size_t begin_ = 0, end_ = 0;
};

/// The TLS handshake within the read deadline; false if it failed or ran out of time.
bool handshake(SSL* tls, const SocketClock& clock) {
  for (;;) {
    const int r = SSL_accept(tls);
    if (r == 1) return true;
    const int e = SSL_get_error(tls, r);
    if (e == SSL_ERROR_WANT_READ ? !clock.wait(POLLIN) : e == SSL_ERROR_WANT_WRITE ? !clock.wait(POLLOUT) : true)
      return false;
  }
}

/// httplib's Server or SSLServer, each connection served by serve_connection.
template <class Base>
class WatchedServer : public Base {
 public:
  template <class... A>
  explicit WatchedServer(double request_read_s, A&&... a)
      : Base(std::forward<A>(a)...),
        request_read_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(request_read_s))) {}

 private:
  bool process_and_close_socket(socket_t sock) override {
    ConnectionScope scope(std::make_shared<HttpConnection>(sock));
    ::fcntl(sock, F_SETFL, ::fcntl(sock, F_GETFL) | O_NONBLOCK);
    const SocketClock clock{sock, Clock::now() + request_read_,
                            ms_of(this->read_timeout_sec_, this->read_timeout_usec_),
                            ms_of(this->write_timeout_sec_, this->write_timeout_usec_)};
    bool served = false;
    if constexpr (std::is_same_v<Base, httplib::SSLServer>) {
      SSL* tls = SSL_new(this->ssl_context());
      if (tls && SSL_set_fd(tls, sock) == 1 && handshake(tls, clock)) {
        ConnectionStream stream(clock, tls);
        served = serve(stream, [tls](httplib::Request& req) { req.ssl = tls; });
        SSL_shutdown(tls);
      }
      if (tls) SSL_free(tls);
    } else {
      ConnectionStream stream(clock);
      served = serve(stream, [](httplib::Request&) {});
    }
    t_connection->close();  // before the descriptor can be reused
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return served;
  }

  bool serve(httplib::Stream& stream, const std::function<void(httplib::Request&)>& setup) {
    bool closed = false;
    return this->process_request(stream, true, closed, setup);
  }

  Clock::duration request_read_;
};

}  // namespace

bool HttpConnection::client_gone() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return true;
  pollfd p{fd_, POLLRDHUP, 0};
  return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR));
}

void HttpConnection::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
}

std::shared_ptr<HttpConnection> current_http_connection() { return t_connection; }

std::unique_ptr<httplib::Server> make_watched_server(const std::string& tls_cert, const std::string& tls_key,
                                                     double request_read_s) {
  if (tls_cert.empty()) return std::make_unique<WatchedServer<httplib::Server>>(request_read_s);
  return std::make_unique<WatchedServer<httplib::SSLServer>>(request_read_s, tls_cert.c_str(), tls_key.c_str());
}

}  // namespace effort
