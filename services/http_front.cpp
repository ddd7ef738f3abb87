#include "services/http_front.h"

#include <google/protobuf/util/json_util.h>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <optional>
#include <thread>
#include <vector>

#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "services/http_connection.h"
#include "services/motion_api.h"
#include "services/proto_convert.h"
#include "services/request_gate.h"
#include "services/status_table.h"

namespace effort {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string error_json(ErrorCode code, const std::string& message) {
  return dump_json(Json{{"error", {{"code", error_code_name(code)}, {"message", message}}}});
}

void send_error(httplib::Response& res, ErrorCode code, const std::string& message) {
  res.status = http_status_of(code);
  res.set_content(error_json(code, message), "application/json");
}

template <class M>
M parse_body(const httplib::Request& req, const char* what) {
  M msg;
  message_from_json(req.body, &msg, what);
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

/// One streamed call: the sampling runs on its own thread; the connection's thread writes its
/// step events and then its result as server-sent events.
struct Progress {
  std::atomic<int> step{0}, steps{0};
  std::atomic<bool> gone{false};  // the client went away: the call is cancelled at its next step
};
/// The sampling's own thread holds only the progress, so that nothing it holds keeps the stream
/// (and the future that owns that thread's result) alive after the connection is gone.
struct Stream {
  std::shared_ptr<Progress> progress = std::make_shared<Progress>();
  std::future<std::string> result;  // the result's JSON
};

std::string sse(const std::string& event, const std::string& data) {
  return "event: " + event + "\ndata: " + data + "\n\n";
}

/// Answers with server-sent events: `step` ({"step": k, "steps": n}) after each DDIM step,
/// then `result` (the response's JSON) or `error` ({"error": ...}, as a failed call's body).
/// The handler waits for the first step, so a request refused before sampling has its HTTP
/// status and error body as any route's; a client that goes away cancels the call.
template <class F>
void stream(const Call& call, httplib::Response& res, F run) {
  auto st = std::make_shared<Stream>();
  Progress& pr = *st->progress;
  Call c = call;
  c.check = [base = call.check, p = st->progress]() -> std::optional<ErrorCode> {
    if (p->gone) return ErrorCode::kCancelled;
    return base ? base() : std::nullopt;
  };
  c.report = [p = st->progress](int step, int steps) { p->steps = steps, p->step = step; };
  st->result = std::async(std::launch::async, [c, run] { return to_json(run(c)); });
  while (pr.step == 0 && st->result.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready) {}
  std::optional<std::string> early;
  if (pr.step == 0) early = st->result.get();  // an error before the first step is thrown from here
  res.set_header("Cache-Control", "no-cache");
  res.set_chunked_content_provider(
      "text/event-stream",
      [st, early, sent = 0](size_t, httplib::DataSink& sink) mutable {
        Progress& p = *st->progress;
        const bool ready = early || st->result.wait_for(std::chrono::milliseconds(10)) == std::future_status::ready;
        for (const int now = p.step; sent < now;) {
          const std::string ev =
              sse("step", "{\"step\": " + std::to_string(++sent) + ", \"steps\": " + std::to_string(p.steps) + "}");
          if (!sink.write(ev.data(), ev.size())) return p.gone = true, false;
        }
        if (!ready) return true;
        std::string ev;
        try {
          ev = sse("result", early ? *early : st->result.get());
        } catch (const Error& e) {
          ev = sse("error", error_json(e.code(), e.what()));
        } catch (const std::exception& e) {
          ev = sse("error", error_json(ErrorCode::kInternal, e.what()));
        }
        if (!sink.write(ev.data(), ev.size())) return p.gone = true, false;
        sink.done();
        return true;
      },
      [st](bool success) {
        if (!success) st->progress->gone = true;
      });
}

/// One route of the JSON API: its method and path, the RPC it is logged and counted as, the
/// Content-Type its body must have, and what it does (`reached` is set once the request is read
/// and the API called: a refusal before that is logged by the caller).
struct HttpRoute {
  const char* method;
  const char* path;
  const char* rpc;
  const char* body_type;
  std::function<void(MotionApi&, const httplib::Request&, httplib::Response&, const Call&, bool& reached)> run;
};

/// A POST whose JSON body is `Req`, answered by `answer(api, request, call, response)`.
template <class Req, class Answer>
HttpRoute body_route(const char* path, const char* rpc, const char* type, Answer answer) {
  return {"POST", path, rpc, "application/json",
          [type, answer](MotionApi& api, const httplib::Request& req, httplib::Response& res, const Call& c,
                         bool& reached) {
            const Req q = parse_body<Req>(req, type);
            reached = true;
            answer(api, q, c, res);
          }};
}

/// A POST whose answer is the API call's message as JSON.
template <class Req, class F>
HttpRoute json_route(const char* path, const char* rpc, const char* type, F call) {
  return body_route<Req>(path, rpc, type, [call](MotionApi& api, const Req& q, const Call& c, httplib::Response& res) {
    res.set_content(to_json(call(api, q, c)), "application/json");
  });
}

/// The same call answered as server-sent events (stream()).
template <class Req, class F>
HttpRoute stream_route(const char* path, const char* rpc, const char* type, F call) {
  return body_route<Req>(path, rpc, type, [call](MotionApi& api, const Req& q, const Call& c, httplib::Response& res) {
    stream(c, res, [&api, q, call](const Call& cc) { return call(api, q, cc); });
  });
}

std::string format_of(const httplib::Request& req, const char* formats) {
  const std::string format = req.has_param("format") ? req.get_param_value("format") : "";
  if (format.empty()) throw Error(ErrorCode::kInvalidArgument, "format", std::string("give ?format=") + formats);
  return format;
}

/// Every route of the JSON API, once: the server registers them, the pre-routing check reads
/// their body types, the logs their RPC names, and the page's 404 lists their paths.
const std::vector<HttpRoute>& api_routes() {
  using v1::ComputeEffortRequest, v1::EditRequest, v1::GenerateRequest, v1::TransferRequest;
  static const std::vector<HttpRoute> routes = {
      {"GET", "/api/info", "GetModelInfo", "",
       [](MotionApi& api, const httplib::Request&, httplib::Response& res, const Call& c, bool& reached) {
         reached = true;
         res.set_content(to_json(api.model_info(c)), "application/json");
       }},
      json_route<GenerateRequest>(
          "/api/generate", "Generate", "GenerateRequest",
          [](MotionApi& a, const GenerateRequest& q, const Call& c) { return a.generate("Generate", q, c); }),
      stream_route<GenerateRequest>(
          "/api/generate/stream", "GenerateStream", "GenerateRequest",
          [](MotionApi& a, const GenerateRequest& q, const Call& c) { return a.generate("GenerateStream", q, c); }),
      json_route<EditRequest>("/api/edit", "Edit", "EditRequest",
                              [](MotionApi& a, const EditRequest& q, const Call& c) { return a.edit("Edit", q, c); }),
      stream_route<EditRequest>(
          "/api/edit/stream", "EditStream", "EditRequest",
          [](MotionApi& a, const EditRequest& q, const Call& c) { return a.edit("EditStream", q, c); }),
      json_route<TransferRequest>(
          "/api/transfer", "Transfer", "TransferRequest",
          [](MotionApi& a, const TransferRequest& q, const Call& c) { return a.transfer(q, c); }),
      {"POST", "/api/import", "ImportMotion", "application/octet-stream",
       [](MotionApi& api, const httplib::Request& req, httplib::Response& res, const Call& c, bool& reached) {
         const std::string format = format_of(req, "npy or bvh");
         reached = true;
         res.set_content(to_json(api.import_motion(req.body, format, c)), "application/json");
       }},
      json_route<ComputeEffortRequest>(
          "/api/effort", "ComputeEffort", "ComputeEffortRequest",
          [](MotionApi& a, const ComputeEffortRequest& q, const Call& c) { return a.compute_effort(q, c); }),
      {"POST", "/api/export", "ExportMotion", "application/json",
       [](MotionApi& api, const httplib::Request& req, httplib::Response& res, const Call& c, bool& reached) {
         const std::string format = format_of(req, "npy, bvh or gif");
         const auto q = parse_body<ComputeEffortRequest>(req, "ComputeEffortRequest");
         reached = true;
         std::string file = api.export_motion(q.motion(), format, c);
         const char* type = format == "gif" ? "image/gif" : format == "bvh" ? "text/plain" : "application/octet-stream";
         res.set_header("Content-Disposition", "attachment; filename=\"motion." + format + "\"");
         res.set_content(file, type);
       }},
  };
  return routes;
}

const HttpRoute* route_of_path(const std::string& path) {
  for (const HttpRoute& r : api_routes())
    if (path == r.path) return &r;
  return nullptr;
}

// The RPC a path names, for the logs and metrics of requests refused before routing: a fixed set,
// so that no client can grow the metrics' labels with paths of its own.
const char* rpc_of_path(const std::string& path) {
  if (path == "/metrics") return "Metrics";
  const HttpRoute* r = route_of_path(path);
  return r ? r->rpc : "other";
}

/// "host:port" -> (host, port), port in [0, 65535].
std::pair<std::string, int> split_address(const std::string& address) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw Error(ErrorCode::kInvalidArgument, "--http", "'" + address + "' is not HOST:PORT");
  std::string host = address.substr(0, colon), port = address.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  long p = -1;
  try {
    size_t used = 0;
    p = std::stol(port, &used);
    if (used != port.size()) p = -1;
  } catch (const std::exception&) {}
  if (p < 0 || p > 65535)
    throw Error(ErrorCode::kInvalidArgument, "--http", "port '" + port + "' is not in [0, 65535]");
  return {host, static_cast<int>(p)};
}

}  // namespace

int http_status_of(ErrorCode code) { return status_row(code).http; }

struct HttpFront::Impl {
  MotionApi* api = nullptr;
  std::unique_ptr<httplib::Server> server;  // an SSLServer with --tls-cert/--tls-key
  std::thread thread;
  int port = 0;
  bool page = false;
  double request_timeout_s = 600;
  std::atomic<bool> stopping{false};
  std::atomic<long long> stop_deadline_ns{0};  // steady-clock time after which work in flight ends

  /// The server's limits, checks and error bodies.
  void configure(const HttpOptions& o);
  /// /metrics, the API's routes (api_routes) and the page.
  void add_routes(const HttpOptions& o);
  /// Binds `address` and starts serving on a thread of its own.
  void listen(const std::string& address);

  /// The log line of a request httplib or the pre-routing check refused (no Call was made).
  void log_refused(const std::string& path, ErrorCode code) {
    Call c;
    c.transport = "http";
    api->log_refused(rpc_of_path(path), c, code);
  }

  static long long now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  }

  Call call_of(const httplib::Request& req) {
    Call c;
    c.transport = "http";
    c.authorization = req.get_header_value("Authorization");
    // A client that went away cancels its call (the connection is asked at each check); each
    // request also has a deadline, and a stopping server ends what is still running at its grace
    // deadline.
    const long long deadline = now_ns() + static_cast<long long>(request_timeout_s * 1e9);
    c.check = [this, deadline, connection = current_http_connection()]() -> std::optional<ErrorCode> {
      if (connection && connection->client_gone()) return ErrorCode::kCancelled;
      const long long now = now_ns();
      if (stopping && now > stop_deadline_ns) return ErrorCode::kUnavailable;
      if (now > deadline) return ErrorCode::kDeadlineExceeded;
      return std::nullopt;
    };
    return c;
  }

  /// Runs one API route: its errors become the JSON error body with their HTTP status. A request
  /// refused before it reached the API (unreadable, or the server stopping) is logged here.
  template <class F>
  void route(const char* rpc, const httplib::Request& req, httplib::Response& res, F&& body) {
    bool reached = false;
    Call call = call_of(req);
    try {
      if (stopping) throw Error(ErrorCode::kUnavailable, "serve", "the server is shutting down");
      body(call, reached);
    } catch (const Error& e) {
      send_error(res, e.code(), e.what());
      if (!reached) api->log_refused(rpc, call, e.code());
    } catch (const std::exception& e) {
      send_error(res, ErrorCode::kInternal, e.what());
      if (!reached) api->log_refused(rpc, call, ErrorCode::kInternal);
    }
  }
};

namespace {

// A plain server, or an HTTPS one with --tls-cert/--tls-key.
std::unique_ptr<httplib::Server> make_server(const HttpOptions& o) {
  if (o.tls_cert.empty() != o.tls_key.empty())
    throw Error(ErrorCode::kInvalidArgument, "--tls-cert", "--tls-cert and --tls-key go together");
  for (const auto& f : {o.tls_cert, o.tls_key})
    if (!f.empty() && !fs::is_regular_file(f)) throw Error(ErrorCode::kNotFound, f, "no such certificate or key file");
  auto server = make_watched_server(o.tls_cert, o.tls_key, o.request_read_s);
  if (!server->is_valid())
    throw Error(ErrorCode::kInvalidArgument, o.tls_cert + " / " + o.tls_key,
                "not a PEM certificate and its private key (OpenSSL refused them)");
  return server;
}

// What the server says at / when it has no page.
std::string no_page_text(const HttpOptions& o) {
  const std::string why =
      o.web_dir.empty()
          ? "no page was found beside the program (BUILD/web or PREFIX/share/effort/web) and no --web-dir was given"
          : o.web_dir + " has no index.html (effort was built without node and npm, or the page's build failed)";
  std::vector<std::string> paths;
  for (const HttpRoute& r : api_routes()) paths.push_back(r.path);
  const std::string last = paths.back();
  paths.pop_back();
  return "The web studio is not available: " + why + ".\nThe JSON API is served at " + join(paths, ", ") + " and " +
         last + ".\n";
}

}  // namespace

void HttpFront::Impl::configure(const HttpOptions& o) {
  httplib::Server& s = *server;
  // One worker per request the host may hold, and a few for the page and quick routes: a full
  // host then answers 429 instead of queueing connections unseen.
  const size_t threads = o.threads;
  s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.set_keep_alive_timeout(2);
  // One request per connection: a request refused on its headers leaves its body unread, and on
  // a kept-alive connection those bytes would be parsed as a next request (one that a cross-site
  // page could smuggle past the Host and Origin checks inside a refused body).
  s.set_keep_alive_max_count(1);
  s.set_read_timeout(10, 0);
  s.set_payload_max_length(o.max_body_bytes);
  // httplib bounds a body by its Content-Length only: chunked, length-less and compressed
  // bodies (which it would inflate without a bound) are refused before they are read.
  s.set_pre_routing_handler([this, gate = o.gate](const httplib::Request& req, httplib::Response& res) {
    auto refuse = [&](int status, ErrorCode code, const std::string& why) {
      res.status = status;
      res.set_content(error_json(code, why), "application/json");
      log_refused(req.path, code);
      return httplib::Server::HandlerResponse::Handled;
    };
    if (auto r = check_origin(gate, req.method, req.get_header_value("Host"), req.get_header_value("Origin")))
      return refuse(r->status, ErrorCode::kPermissionDenied, r->message);
    if (req.method != "POST" && req.method != "PUT") return httplib::Server::HandlerResponse::Unhandled;
    const std::string encoding = req.get_header_value("Content-Encoding");
    if (req.has_header("Transfer-Encoding"))
      return refuse(411, ErrorCode::kInvalidArgument, "chunked bodies are not accepted; send a Content-Length");
    if (!req.has_header("Content-Length"))
      return refuse(411, ErrorCode::kInvalidArgument, "a POST needs a Content-Length");
    if (!encoding.empty() && encoding != "identity")
      return refuse(415, ErrorCode::kInvalidArgument,
                    "Content-Encoding '" + encoding + "' is not accepted; send the JSON as it is");
    const HttpRoute* route = route_of_path(req.path);
    const std::string expected = route && *route->body_type ? route->body_type : "application/json";
    if (auto r = check_content_type(req.get_header_value("Content-Type"), expected))
      return refuse(r->status, ErrorCode::kInvalidArgument, r->message);
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Errors httplib raises itself (an unknown route, a body over the limit, an unreadable
  // request) get the same JSON body, so every client sees a message.
  s.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    ErrorCode code = ErrorCode::kInvalidArgument;
    std::string message = "the request could not be read (HTTP " + std::to_string(res.status) + ")";
    if (res.status == 413)
      code = ErrorCode::kResourceExhausted, message = "the request body is over the limit";
    else if (res.status == 404)
      code = ErrorCode::kNotFound, message = req.path + " is not a route or file of this server";
    else if (res.status >= 500)
      code = ErrorCode::kInternal;
    res.set_content(error_json(code, message), "application/json");
    log_refused(req.path, code);
  });
  // httplib sets SO_REUSEPORT by default, so a second server on a port in use would start and
  // share it: SO_REUSEADDR alone still allows a restart while old connections linger.
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
}

void HttpFront::Impl::add_routes(const HttpOptions& o) {
  httplib::Server& s = *server;
  s.Get("/metrics", [this](const httplib::Request& req, httplib::Response& res) {
    try {
      res.set_content(api->metrics_text(call_of(req)), "text/plain; version=0.0.4; charset=utf-8");
    } catch (const Error& e) {
      send_error(res, e.code(), e.what());
    }
  });
  // A metrics-only front (`serve --metrics`) has no API and no page.
  if (o.metrics_only) return;
  for (const HttpRoute& r : api_routes()) {
    auto handler = [this, &r](const httplib::Request& req, httplib::Response& res) {
      route(r.rpc, req, res, [&](const Call& c, bool& reached) { r.run(*api, req, res, c, reached); });
    };
    if (std::string(r.method) == "GET")
      s.Get(r.path, handler);
    else
      s.Post(r.path, handler);
  }
  page = !o.web_dir.empty() && fs::exists(fs::path(o.web_dir) / "index.html");
  if (page) {
    s.set_mount_point("/", o.web_dir);
    // The page and the server change together: a browser must not keep an old studio.js that
    // asks another API (an explicit absolute 0 once meant "unset").
    s.set_file_request_handler(
        [](const httplib::Request&, httplib::Response& res) { res.set_header("Cache-Control", "no-cache"); });
  } else {
    s.Get("/", [text = no_page_text(o)](const httplib::Request&, httplib::Response& res) {
      res.status = 404;
      res.set_content(text, "text/plain");
    });
  }
}

void HttpFront::Impl::listen(const std::string& address) {
  auto [host, wanted] = split_address(address);
  if (wanted == 0) {
    port = server->bind_to_any_port(host);
    if (port < 0) port = 0;
  } else if (server->bind_to_port(host, wanted)) {
    port = wanted;
  }
  if (port <= 0)
    throw Error(ErrorCode::kIo, address,
                "cannot listen there: the port is in use (another server?) or this is not an address of this machine");
  thread = std::thread([this] {
    if (!server->listen_after_bind() && !stopping) log::error("http: the server stopped listening on port ", port);
  });
  // stop() only reaches a server that is running: wait for it, so a quick stop cannot hang.
  for (int i = 0; i < 5000 && !server->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (!server->is_running()) {
    server->stop();
    thread.detach();
    throw Error(ErrorCode::kIo, address, "the HTTP server did not start");
  }
}

HttpFront::HttpFront(MotionApi& api, const HttpOptions& o) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.api = &api;
  m.request_timeout_s = o.request_timeout_s;
  split_address(o.address);  // a bad address is refused before anything starts
  m.server = make_server(o);
  m.configure(o);
  m.add_routes(o);
  m.listen(o.address);
  log::info("http on port ", m.port, " (", o.address,
            m.page ? ", web studio from " + o.web_dir : ", API only: no web studio page", ")");
}

HttpFront::~HttpFront() { stop(); }

int HttpFront::port() const { return impl_->port; }
bool HttpFront::has_page() const { return impl_->page; }

void HttpFront::begin_stop(double grace_s) {
  impl_->stop_deadline_ns = Impl::now_ns() + static_cast<long long>(grace_s * 1e9);
  impl_->stopping = true;
}

void HttpFront::stop() {
  impl_->stopping = true;
  impl_->server->stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace effort
