#pragma once
// The HTTP side of `mograd serve`: the page (web_assets.h) and the JSON API over one
// EditorSession (docs/editor.md lists the endpoints). Every request is checked first:
// Host and Origin must name this server (request_guard.h), API calls must be POST with a JSON
// body no larger than kMaxRequestBytes; a malformed one is answered 4xx with
// {"error": "..."} and the server keeps serving.
#include <memory>
#include <string>

#include "train/serve/editor_session.h"

namespace httplib {
class Server;
}

namespace mograd::serve {

class EditorServer {
 public:
  explicit EditorServer(EditorSession& session);
  ~EditorServer();

  // Binds `host`:`port` (0: a free port) → the port bound; fails naming the address.
  int bind(const std::string& host, int port);
  void run();   // serves until stop(); call after bind
  void stop();  // from any thread

 private:
  void routes();
  static void configure_connections(httplib::Server& h);  // sizes, timeouts, keep-alive
  void guard_requests(httplib::Server& h);                 // Host and Origin checks, error answers
  static void serve_page(httplib::Server& h);              // the page's built-in assets
  void api_routes(httplib::Server& h);                     // /api/*: the session's operations
  EditorSession& session_;
  std::unique_ptr<httplib::Server> http_;
  std::string host_;
  int port_ = 0;
};

}  // namespace mograd::serve
