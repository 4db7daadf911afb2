// The pieces `mograd serve` checks a request with, without a server: the Host and Origin
// rules (DNS rebinding, other sites) and the request bodies' parsers.
#include <fstream>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/support/test_support.h"
#include "train/serve/editor_requests.h"
#include "train/serve/request_guard.h"

namespace mograd::serve {
namespace {

TEST(ServeGuard, HostMustNameTheServerWithItsPort) {
  const AllowedHosts local = allowed_hosts("127.0.0.1", 8080);
  for (const char* ok : {"127.0.0.1:8080", "localhost:8080", "LOCALHOST:8080", "[::1]:8080"})
    EXPECT_EQ(check_host(ok, local), "") << ok;
  for (const char* bad : {"", "127.0.0.1", "127.0.0.1:8081", "evil.example:8080", "localhost.evil.example:8080",
                          "127.0.0.1:8080x", "[::1:8080", "::1:8080", "127.0.0.1:99999999999", "a:b:8080"})
    EXPECT_NE(check_host(bad, local), "") << bad;
  const AllowedHosts exposed = allowed_hosts("192.168.1.5", 9000);
  EXPECT_EQ(check_host("192.168.1.5:9000", exposed), "");
  EXPECT_NE(check_host("localhost:9000", exposed), "");
}

TEST(ServeGuard, OriginMustBeTheServersOwnPage) {
  const AllowedHosts local = allowed_hosts("127.0.0.1", 8080);
  EXPECT_EQ(check_origin("", local), "");
  EXPECT_EQ(check_origin("http://127.0.0.1:8080", local), "");
  EXPECT_EQ(check_origin("http://localhost:8080", local), "");
  for (const char* bad : {"null", "http://evil.example", "https://127.0.0.1:8080", "http://127.0.0.1:8081",
                          "http://127.0.0.1:8080/path", "file://"})
    EXPECT_NE(check_origin(bad, local), "") << bad;
}

TEST(ServeGuard, OnlyRegularFilesAreOpenedOrSaved) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("mograd_serve_regular_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "take.csv") << "jawOpen\n0\n";
  ASSERT_EQ(::mkfifo((dir / "pipe.csv").c_str(), 0600), 0);
  EXPECT_NO_THROW(require_regular_file(dir / "take.csv", "take.csv"));
  EXPECT_NO_THROW(require_regular_file(dir / "absent.csv", "absent.csv"));
  EXPECT_NE(test::error_of([&] { require_regular_file(dir / "pipe.csv", "pipe.csv"); }).find("'pipe.csv' is a FIFO"), std::string::npos);
  std::filesystem::create_symlink(dir / "pipe.csv", dir / "link.csv");  // what a link leads to is checked
  EXPECT_NE(test::error_of([&] { require_regular_file(dir / "link.csv", "link.csv"); }).find("'link.csv' is a FIFO"), std::string::npos);
  EXPECT_NE(test::error_of([&] { require_regular_file(dir, "d"); }).find("'d' is a directory"), std::string::npos);
  EXPECT_NE(test::error_of([&] { require_regular_file("/dev/null", "null"); }).find("'null' is a character device"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(ServeGuard, PathsStayUnderTheRoot) {
  const std::filesystem::path root = std::filesystem::canonical(std::filesystem::temp_directory_path());
  EXPECT_EQ(resolve_under(root, "a/b.csv"), root / "a" / "b.csv");
  EXPECT_EQ(resolve_under(root, "./b.csv"), root / "b.csv");
  EXPECT_NE(test::error_of([&] { resolve_under(root, ""); }).find("no file name"), std::string::npos);
  EXPECT_NE(test::error_of([&] { resolve_under(root, "a/../../b"); }).find("climbs out"), std::string::npos);
  EXPECT_NE(test::error_of([&] { resolve_under(root, "/etc/passwd"); }).find("absolute path"), std::string::npos);
  EXPECT_NE(test::error_of([&] { resolve_under(root, std::string("a\0b", 3)); }).find("NUL"), std::string::npos);
}

TEST(ServeRequests, BodiesAreCheckedAgainstTheTake) {
  const TakeShape shape{2, {100, 50}, {"eyelid_left", "inner_lip_vertical"}};
  const EditRequest e = parse_edit_request(R"({"take": 1, "first": 48, "curves": {"eyelid_left": [0.5, 0.25]}})", shape);
  EXPECT_EQ(e.take, 1);
  EXPECT_EQ(e.first, 48);
  EXPECT_EQ(e.curves.at("eyelid_left"), (std::vector<float>{0.5f, 0.25f}));
  EXPECT_NE(test::error_of([&] { parse_edit_request(R"({"take": 1, "first": 49, "curves": {"eyelid_left": [0.5, 0.25]}})", shape); })
                .find("run past the take's 50 frames"),
            std::string::npos);
  const FillRequest f = parse_fill_request(R"({"first": 3, "end": 9, "guide": "keyframes", "seed": 18446744073709551615, "keyframes": [4]})", shape);
  EXPECT_EQ(f.seed, 18446744073709551615ull);
  EXPECT_EQ(f.keyframes, std::vector<std::int64_t>{4});
  // Every keyframe is kept, sorted and once each; one outside the span is refused, not ignored.
  EXPECT_EQ(parse_fill_request(R"({"first": 3, "end": 9, "keyframes": [8, 4, 8, 3]})", shape).keyframes,
            (std::vector<std::int64_t>{3, 4, 8}));
  EXPECT_NE(test::error_of([&] { parse_fill_request(R"({"first": 3, "end": 9, "keyframes": [4, 9]})", shape); })
                .find("keyframe 9 is outside the span 3:9"),
            std::string::npos);
  EXPECT_EQ(f.count, 1);
  EXPECT_NE(test::error_of([&] { parse_span_request(R"({"first": 3})", shape); }).find("has no 'end'"), std::string::npos);
  EXPECT_NE(test::error_of([&] { parse_span_request(R"({"first": 3, "end": 101})", shape); }).find("'end' = 101 must be in [1, 100]"),
            std::string::npos);
  EXPECT_EQ(parse_save_request(R"({"path": "a.csv"})", shape).format, "csv");
  EXPECT_NE(test::error_of([&] { parse_save_request(R"({"path": 3})", shape); }).find("'path' must be a string"), std::string::npos);
  EXPECT_EQ(parse_take_request("", shape), 0);
  EXPECT_NE(test::error_of([&] { parse_take_request(R"({"take": -1})", shape); }).find("'take' = -1 must be in [0, 1]"), std::string::npos);
  EXPECT_EQ(parse_open_request(R"({"path": "b.h5", "seq": "s1"})").seq, "s1");
}

}  // namespace
}  // namespace mograd::serve
