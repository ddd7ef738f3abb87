#pragma once
// The HTTP front's connections, served by the front itself rather than httplib's own loop, for
// two things cpp-httplib 0.11 cannot do:
// - reading a request (its headers and body) has one deadline in all, so a client that trickles
//   bytes (slowloris) holds a worker for at most that long, not for as long as each byte comes
//   within the per-read timeout;
// - a handler can ask whether its client is still connected, so that a plain (non-streamed)
//   route whose client went away is cancelled at its next sampler step instead of running on.
// One request per connection (the front sets keep-alive to 1), answered with Connection: close.
#include <httplib.h>

#include <memory>
#include <mutex>
#include <string>

namespace effort {

/// The socket a request arrived on, as the request's own calls see it (they may run on other
/// threads and outlive the connection: once it is closed the client counts as gone).
class HttpConnection {
 public:
  explicit HttpConnection(int fd) : fd_(fd) {}
  /// The client closed or reset its side (a client that half-closes after its request counts as
  /// gone, as with Go's net/http).
  bool client_gone() const;
  /// Marks the socket closed before its descriptor is released (and may be reused).
  void close();

 private:
  mutable std::mutex mutex_;
  int fd_;
  bool closed_ = false;
};

/// The connection the calling thread is serving a request on; null outside one.
std::shared_ptr<HttpConnection> current_http_connection();

/// A plain or (with both PEM files) HTTPS server whose clients must send a whole request within
/// `request_read_s` seconds of connecting; each read also has the per-read timeout set on it.
std::unique_ptr<httplib::Server> make_watched_server(const std::string& tls_cert, const std::string& tls_key,
                                                     double request_read_s);

}  // namespace effort
