#pragma once
// Which HTTP requests the front end takes at all, before any route runs: a desktop server must
// not be driven by the web pages its user happens to visit. A page elsewhere can make the
// browser send requests (a DNS-rebound name, a cross-site form or fetch); the Host, the Origin
// and the Content-Type are what tells those apart from the studio and from scripts.
#include <optional>
#include <string>
#include <vector>

namespace effort {

/// The names a Host (or an Origin) may carry besides the ones taken by default: IP literals,
/// `localhost` and names under `.localhost` (a rebound name is always a domain name). An entry
/// "example.org" takes that name; ".example.org" that name and every name under it.
struct RequestGate {
  std::vector<std::string> allowed_hosts;
};

/// Why a request is refused: the HTTP status (421, 403 or 415) and a message naming the header.
struct GateRefusal {
  int status = 403;
  std::string message;
};

/// The host part of a Host header or an Origin's authority ("name", "name:port", "[::1]:port"),
/// lower-cased; empty if it cannot be read.
std::string host_name_of(const std::string& authority);

/// Whether `name` (a host_name_of) is one the gate takes.
bool host_allowed(const RequestGate& gate, const std::string& name);

/// Whether a listening address ("HOST:PORT", as --http takes it) is reachable from this machine
/// only: a loopback IP or localhost. 0.0.0.0, ::, a LAN address or a name are not.
bool loopback_address(const std::string& address);

/// Checks where a request comes from: its Host on every request; on a POST or PUT also a
/// foreign Origin (a browser page's origin must be the server's own, or an allowed host's).
/// Empty when it may go on.
std::optional<GateRefusal> check_origin(const RequestGate& gate, const std::string& method, const std::string& host,
                                        const std::string& origin);

/// Checks a body's Content-Type against `expected_type` (parameters such as charset allowed):
/// a browser sends text/plain or a form type across sites without asking, never JSON.
std::optional<GateRefusal> check_content_type(const std::string& content_type, const std::string& expected_type);

}  // namespace effort
