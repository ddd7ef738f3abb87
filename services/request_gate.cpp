#include "services/request_gate.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>

#include "framework/core/strings.h"

namespace effort {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ip_literal(const std::string& name) {
  unsigned char buf[16];
  return inet_pton(AF_INET, name.c_str(), buf) == 1 || inet_pton(AF_INET6, name.c_str(), buf) == 1;
}

// "application/json; charset=utf-8" -> "application/json"
std::string media_type(const std::string& content_type) {
  std::string t = lower(content_type.substr(0, content_type.find(';')));
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  size_t b = 0;
  while (b < t.size() && std::isspace(static_cast<unsigned char>(t[b]))) ++b;
  return t.substr(b);
}

}  // namespace

std::string host_name_of(const std::string& authority) {
  std::string a = lower(authority);
  if (a.empty()) return "";
  if (a.front() == '[') {
    const size_t close = a.find(']');
    if (close == std::string::npos) return "";
    const std::string rest = a.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return "";
    return a.substr(1, close - 1);
  }
  const size_t colon = a.find(':');
  if (colon != std::string::npos && a.find(':', colon + 1) != std::string::npos) return a;  // a bare IPv6 literal
  std::string name = a.substr(0, colon);
  if (!name.empty() && name.back() == '.') name.pop_back();  // "localhost." is localhost
  return name;
}

namespace {

// One of the gate's --allowed-host entries names it.
bool listed(const RequestGate& gate, const std::string& name) {
  for (const auto& entry : gate.allowed_hosts) {
    const std::string e = lower(entry);
    if (e == name) return true;
    if (e.size() > 1 && e.front() == '.' && (ends_with(name, e) || name == e.substr(1))) return true;
  }
  return false;
}

}  // namespace

bool host_allowed(const RequestGate& gate, const std::string& name) {
  if (name.empty()) return false;
  return ip_literal(name) || name == "localhost" || ends_with(name, ".localhost") || listed(gate, name);
}

bool loopback_address(const std::string& address) {
  const std::string name = host_name_of(address);
  if (name == "localhost") return true;
  unsigned char v4[4];
  if (inet_pton(AF_INET, name.c_str(), v4) == 1) return v4[0] == 127;
  in6_addr v6;
  if (inet_pton(AF_INET6, name.c_str(), &v6) != 1) return false;
  // ::1, or an IPv4-mapped 127.x.y.z.
  return IN6_IS_ADDR_LOOPBACK(&v6) || (IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127);
}

std::optional<GateRefusal> check_origin(const RequestGate& gate, const std::string& method, const std::string& host,
                                        const std::string& origin) {
  // A request without a Host comes from no browser (HTTP/1.1 makes it send one): nothing to rebind.
  if (!host.empty() && !host_allowed(gate, host_name_of(host)))
    return GateRefusal{421, "Host '" + host +
                                "' is not a name this server answers to (an IP address, localhost, or an "
                                "--allowed-host entry)"};
  if (method != "POST" && method != "PUT") return std::nullopt;
  if (!origin.empty()) {
    // The studio's own page sends its origin, which names the same host as the request.
    const size_t scheme = origin.find("://");
    const std::string authority = scheme == std::string::npos ? "" : origin.substr(scheme + 3);
    const bool same = !authority.empty() && lower(authority) == lower(host);
    // Another page on this machine (another port) is not the studio: only the server's own
    // origin or a listed host's (a reverse proxy's public name) may post.
    if (!same && !listed(gate, host_name_of(authority)))
      return GateRefusal{403, "Origin '" + origin +
                                  "' is another site: this server takes state-changing requests only from its "
                                  "own page, scripts without an Origin, or an --allowed-host origin"};
  }
  return std::nullopt;
}

std::optional<GateRefusal> check_content_type(const std::string& content_type, const std::string& expected_type) {
  if (media_type(content_type) != expected_type)
    return GateRefusal{415, "Content-Type '" + content_type + "' is not accepted here: send " + expected_type};
  return std::nullopt;
}

}  // namespace effort
