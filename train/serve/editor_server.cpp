#include "train/serve/editor_server.h"

#include <chrono>
#include <httplib.h>

#include "tensor/error.h"
#include "train/serve/editor_json.h"
#include "train/serve/request_guard.h"
#include "train/serve/web_assets.h"

namespace mograd::serve {
namespace {

using nlohmann::json;

// Debian's cpp-httplib compresses "application/json" answers with Brotli at its highest
// quality when the browser accepts it, which makes a 100 kB edit answer take most of a
// second; the same type with its charset spelled out is left as it is (over the loopback
// compression saves nothing).
constexpr const char* kJson = "application/json; charset=utf-8";

void reply_error(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(json{{"error", message}}.dump(), kJson);
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

EditorServer::EditorServer(EditorSession& session) : session_(session), http_(std::make_unique<httplib::Server>()) {
  routes();
}

EditorServer::~EditorServer() = default;

int EditorServer::bind(const std::string& host, int port) {
  host_ = host;
  port_ = port == 0 ? http_->bind_to_any_port(host) : (http_->bind_to_port(host, port) ? port : -1);
  if (port_ <= 0) fail("[serve] cannot listen on {}:{} (in use, or not an address of this machine)", host, port);
  return port_;
}

void EditorServer::run() { http_->listen_after_bind(); }
void EditorServer::stop() { http_->stop(); }

void EditorServer::routes() {
  httplib::Server& h = *http_;
  configure_connections(h);
  guard_requests(h);
  serve_page(h);
  api_routes(h);
}

void EditorServer::configure_connections(httplib::Server& h) {
  h.set_payload_max_length(kMaxRequestBytes);
  // An answer is one write: without this, Nagle's algorithm holds it for the client's
  // delayed ACK, which adds tens of milliseconds to every edit.
  h.set_tcp_nodelay(true);
  // A drag sends an edit per mouse move: keep the page's connection instead of reopening it
  // every 5 requests (httplib's default).
  h.set_keep_alive_max_count(1000);
  h.set_read_timeout(10, 0);
  h.set_write_timeout(10, 0);
}

void EditorServer::guard_requests(httplib::Server& h) {
  // Before any route: the request must be addressed to this server, from its own page.
  h.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    const AllowedHosts hosts = allowed_hosts(host_, port_);
    std::string why = check_host(req.get_header_value("Host"), hosts);
    if (why.empty()) why = check_origin(req.get_header_value("Origin"), hosts);
    if (why.empty() && req.method == "POST" && req.get_header_value("Content-Type").rfind("application/json", 0) != 0)
      why = "API requests must have Content-Type: application/json";
    if (why.empty()) return httplib::Server::HandlerResponse::Unhandled;
    reply_error(res, 403, why);
    return httplib::Server::HandlerResponse::Handled;
  });
  // What httplib answers itself (an unknown path, a body over the limit, a bad request line)
  // gets a message too.
  h.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const std::string what = res.status == 404   ? "no such page or endpoint: " + req.path.substr(0, 200)
                             : res.status == 413 ? "request body too large (at most " + std::to_string(kMaxRequestBytes) + " bytes)"
                                                 : "malformed request (" + std::to_string(res.status) + ")";
    reply_error(res, res.status, what);
  });
  h.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const Error& e) {
      reply_error(res, 400, e.what());
    } catch (const std::bad_alloc&) {
      reply_error(res, 507, "out of memory");
    } catch (const std::exception& e) {
      reply_error(res, 500, e.what());
    }
  });
}

void EditorServer::serve_page(httplib::Server& h) {
  for (const WebAsset& a : web_assets())
    h.Get(std::string(a.path), [a](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data:");
      res.set_header("X-Frame-Options", "DENY");
      res.set_content(std::string(a.body), std::string(a.content_type));
    });
}

void EditorServer::api_routes(httplib::Server& h) {
  const auto api = [&h](const char* path, auto&& handler) {
    h.Post(path, [handler](const httplib::Request& req, httplib::Response& res) {
      const auto start = std::chrono::steady_clock::now();
      json out = handler(req.body);
      out["server_ms"] = ms_since(start);
      res.set_content(out.dump(), kJson);
    });
  };
  EditorSession& s = session_;
  api("/api/session", [&s](const std::string&) { return session_json(s); });
  api("/api/take", [&s](const std::string& body) { return take_json(s, parse_take_request(body, s.shape())); });
  api("/api/edit", [&s](const std::string& body) {
    const EditRequest r = parse_edit_request(body, s.shape());
    const EditResult e = s.edit(r);
    json out = current_json(s, r.take);
    if (r.preview) out["current"] = state_json(s, e.preview);
    out["preview"] = r.preview;
    out["model_ms"] = e.model_ms;
    return out;
  });
  api("/api/undo", [&s](const std::string& body) {
    const std::int64_t t = parse_take_request(body, s.shape());
    const bool changed = s.undo(t);
    json out = current_json(s, t);
    out["changed"] = changed;
    return out;
  });
  api("/api/redo", [&s](const std::string& body) {
    const std::int64_t t = parse_take_request(body, s.shape());
    const bool changed = s.redo(t);
    json out = current_json(s, t);
    out["changed"] = changed;
    return out;
  });
  api("/api/reset", [&s](const std::string& body) {
    const std::int64_t t = parse_take_request(body, s.shape());
    s.reset(t);
    return current_json(s, t);
  });
  // The whole take, as /api/take: the original (what Reset goes back to) is the file as read now.
  api("/api/reload", [&s](const std::string& body) {
    const std::int64_t t = parse_take_request(body, s.shape());
    s.reload(t);
    return take_json(s, t);
  });
  api("/api/fill", [&s](const std::string& body) {
    const FillRequest r = parse_fill_request(body, s.shape());
    json candidates = json::array();
    for (const Tensor& c : s.fill_candidates(r)) candidates.push_back(columns_json(c, s.layout().channels));
    return json{{"first", r.span.first}, {"end", r.span.end}, {"seed", r.seed}, {"candidates", candidates}};
  });
  api("/api/fill/apply", [&s](const std::string& body) {
    const FillRequest r = parse_fill_request(body, s.shape());
    s.apply_fill(r);
    return current_json(s, r.span.take);
  });
  api("/api/clean", [&s](const std::string& body) {
    const SpanRequest r = parse_span_request(body, s.shape());
    s.clean(r);
    return current_json(s, r.take);
  });
  api("/api/save", [&s](const std::string& body) {
    const std::string file = s.save(parse_save_request(body, s.shape()));
    return json{{"saved", file}};
  });
  api("/api/open", [&s](const std::string& body) {
    const OpenRequest r = parse_open_request(body);
    return take_json(s, s.open(r.path, r.seq));
  });
}

}  // namespace mograd::serve
