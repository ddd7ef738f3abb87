#include "services/http_front.h"

#include <google/protobuf/util/json_util.h>
#include <httplib.h>

#include <filesystem>
#include <thread>

#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "services/motion_api.h"

namespace effort {
namespace {

namespace fs = std::filesystem;

std::string error_json(ErrorCode code, const std::string& message) {
  return std::string("{\"error\": {\"code\": ") + json_string(error_code_name(code)) + ", \"message\": " + json_string(message) + "}}";
}

void send_error(httplib::Response& res, ErrorCode code, const std::string& message) {
  res.status = http_status_of(code);
  res.set_content(error_json(code, message), "application/json");
}

template <class M>
M parse_body(const httplib::Request& req, const char* what) {
  M msg;
  if (req.body.empty()) throw Error(ErrorCode::kInvalidArgument, what, "the request body is empty; send a JSON object");
  google::protobuf::util::JsonParseOptions o;
  o.ignore_unknown_fields = false;  // a misspelt field is an error, not a silent default
  auto st = google::protobuf::util::JsonStringToMessage(req.body, &msg, o);
  if (!st.ok()) throw Error(ErrorCode::kInvalidArgument, what, "not a valid JSON " + std::string(what) + ": " + std::string(st.message()));
  return msg;
}

std::string to_json(const google::protobuf::Message& msg) {
  google::protobuf::util::JsonPrintOptions o;
  o.always_print_primitive_fields = true;
  o.preserve_proto_field_names = true;
  std::string out;
  auto st = google::protobuf::util::MessageToJsonString(msg, &out, o);
  if (!st.ok()) throw Error(ErrorCode::kInternal, "http", "cannot write JSON: " + std::string(st.message()));
  return out;
}

/// "host:port" -> (host, port), port in [0, 65535].
std::pair<std::string, int> split_address(const std::string& address) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0) throw Error(ErrorCode::kInvalidArgument, "--http", "'" + address + "' is not HOST:PORT");
  std::string host = address.substr(0, colon), port = address.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  long p = -1;
  try {
    size_t used = 0;
    p = std::stol(port, &used);
    if (used != port.size()) p = -1;
  } catch (const std::exception&) {
  }
  if (p < 0 || p > 65535) throw Error(ErrorCode::kInvalidArgument, "--http", "port '" + port + "' is not in [0, 65535]");
  return {host, static_cast<int>(p)};
}

}  // namespace

int http_status_of(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kConfig: return 400;
    case ErrorCode::kUnauthenticated: return 401;
    case ErrorCode::kNotFound: return 404;
    case ErrorCode::kResourceExhausted: return 429;
    case ErrorCode::kCancelled: return 499;
    case ErrorCode::kUnavailable: return 503;
    case ErrorCode::kDeadlineExceeded: return 504;
    case ErrorCode::kIo:
    case ErrorCode::kInternal: return 500;
  }
  return 500;
}

struct HttpFront::Impl {
  MotionApi* api = nullptr;
  httplib::Server server;
  std::thread thread;
  int port = 0;
  bool page = false;

  Call call_of(const httplib::Request& req) const {
    Call c;
    c.transport = "http";
    c.authorization = req.get_header_value("Authorization");
    return c;
  }

  /// Runs one API route: its errors become the JSON error body with their HTTP status.
  template <class F>
  void route(const httplib::Request& req, httplib::Response& res, F&& body) {
    try {
      body(call_of(req));
    } catch (const Error& e) {
      send_error(res, e.code(), e.what());
    } catch (const std::exception& e) {
      send_error(res, ErrorCode::kInternal, e.what());
    }
  }
};

HttpFront::HttpFront(MotionApi& api, const HttpOptions& o) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.api = &api;
  auto [host, port] = split_address(o.address);
  httplib::Server& s = m.server;
  s.set_payload_max_length(o.max_body_bytes);
  s.Get("/api/info", [&m](const httplib::Request& req, httplib::Response& res) {
    m.route(req, res, [&](const Call& c) { res.set_content(to_json(m.api->model_info(c)), "application/json"); });
  });
  s.Post("/api/generate", [&m](const httplib::Request& req, httplib::Response& res) {
    m.route(req, res, [&](const Call& c) {
      auto q = parse_body<v1::GenerateRequest>(req, "GenerateRequest");
      res.set_content(to_json(m.api->generate("Generate", q, c)), "application/json");
    });
  });
  s.Post("/api/effort", [&m](const httplib::Request& req, httplib::Response& res) {
    m.route(req, res, [&](const Call& c) {
      auto q = parse_body<v1::ComputeEffortRequest>(req, "ComputeEffortRequest");
      res.set_content(to_json(m.api->compute_effort(q, c)), "application/json");
    });
  });
  s.Post("/api/export", [&m](const httplib::Request& req, httplib::Response& res) {
    m.route(req, res, [&](const Call& c) {
      const std::string format = req.has_param("format") ? req.get_param_value("format") : "";
      if (format.empty()) throw Error(ErrorCode::kInvalidArgument, "format", "give ?format=npy, bvh or gif");
      auto q = parse_body<v1::ComputeEffortRequest>(req, "ComputeEffortRequest");
      std::string file = m.api->export_motion(q.motion(), format, c);
      const char* type = format == "gif" ? "image/gif" : format == "bvh" ? "text/plain" : "application/octet-stream";
      res.set_header("Content-Disposition", "attachment; filename=\"motion." + format + "\"");
      res.set_content(file, type);
    });
  });
  m.page = !o.web_dir.empty() && fs::exists(fs::path(o.web_dir) / "index.html");
  if (m.page) {
    s.set_mount_point("/", o.web_dir);
  } else {
    const std::string why = o.web_dir.empty() ? "no --web-dir was given"
                                              : o.web_dir + " has no index.html (effort was built without node and npm, or the page's build failed)";
    s.Get("/", [why](const httplib::Request&, httplib::Response& res) {
      res.status = 404;
      res.set_content("The web studio is not available: " + why + ".\nThe JSON API is served at /api/info, /api/generate, /api/effort and /api/export.\n",
                      "text/plain");
    });
  }
  // Errors httplib raises itself (an unknown route, a body over the limit) get the same JSON body.
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413) res.set_content(error_json(ErrorCode::kInvalidArgument, "the request body is over the limit"), "application/json");
    else if (res.status == 404) res.set_content(error_json(ErrorCode::kNotFound, req.path + " is not a route or file of this server"), "application/json");
  });
  if (port == 0) {
    m.port = s.bind_to_any_port(host);
    if (m.port < 0) m.port = 0;
  } else if (s.bind_to_port(host, port)) {
    m.port = port;
  }
  if (m.port <= 0) throw Error(ErrorCode::kIo, o.address, "cannot listen there (in use, or not an address of this machine)");
  m.thread = std::thread([&m] { m.server.listen_after_bind(); });
  // stop() only reaches a server that is running: wait for it, so a quick stop cannot hang.
  for (int i = 0; i < 5000 && !m.server.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  log::info("http on port ", m.port, " (", o.address, m.page ? ", web studio from " + o.web_dir : ", API only: no web studio page", ")");
}

HttpFront::~HttpFront() { stop(); }

int HttpFront::port() const { return impl_->port; }
bool HttpFront::has_page() const { return impl_->page; }

void HttpFront::stop() {
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace effort
