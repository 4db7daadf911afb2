#pragma once
// A `mograd serve` session and its HTTP server on 127.0.0.1 (a free port, a thread of its
// own) for the endpoint tests, and a client posting JSON to it as the page does.
#include <gtest/gtest.h>

#include <httplib.h>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/support/test_support.h"
#include "train/serve/editor_server.h"

namespace mograd::test {

class ServeServerTest : public TempDirTest {
 protected:
  using json = nlohmann::json;

  void start(const serve::EditorFiles& files, const std::string& take) {
    session_ = std::make_unique<serve::EditorSession>(files, std::filesystem::canonical(dir_));
    session_->open(take, "", /*trusted=*/true);
    server_ = std::make_unique<serve::EditorServer>(*session_);
    port_ = server_->bind("127.0.0.1", 0);
    thread_ = std::thread([this] { server_->run(); });
    client_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
    // listen_after_bind may not have started accepting yet; the socket is bound, so the
    // connection waits in the backlog.
  }

  void TearDown() override {
    if (server_) {
      server_->stop();
      thread_.join();
    }
    TempDirTest::TearDown();
  }

  // POST → (status, body as JSON).
  std::pair<int, json> post(const std::string& endpoint, const std::string& body, httplib::Headers headers = {}) {
    auto res = client_->Post(endpoint.c_str(), headers, body, "application/json");
    EXPECT_TRUE(res) << endpoint << ": no answer";
    if (!res) return {0, {}};
    json j = json::parse(res->body, nullptr, false);
    return {res->status, j};
  }
  json ok(const std::string& endpoint, const json& body) {
    auto [status, j] = post(endpoint, body.dump());
    EXPECT_EQ(status, 200) << endpoint << ": " << j.dump().substr(0, 300);
    return j;
  }
  std::string error(const std::string& endpoint, const std::string& body, int expected_status = 400) {
    auto [status, j] = post(endpoint, body);
    EXPECT_EQ(status, expected_status) << endpoint << " " << body.substr(0, 100);
    return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : "";
  }

  std::unique_ptr<serve::EditorSession> session_;
  std::unique_ptr<serve::EditorServer> server_;
  std::unique_ptr<httplib::Client> client_;
  std::thread thread_;
  int port_ = 0;
};

// Σ |a − b| over two [C][T] arrays.
inline double distance(const nlohmann::json& a, const nlohmann::json& b) {
  double d = 0;
  for (std::size_t c = 0; c < a.size(); ++c)
    for (std::size_t t = 0; t < a[c].size(); ++t) d += std::abs(a[c][t].get<double>() - b[c][t].get<double>());
  return d;
}

}  // namespace mograd::test
