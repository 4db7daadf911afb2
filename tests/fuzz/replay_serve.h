#pragma once
// What fuzz_serve_request does with one input, shared by the target and the ordinary suite's
// replay of its seeds and regressions (tests/serve/test_serve_fuzz_replay.cpp): every body
// parser of `mograd serve` against a fixed take, the Host and Origin checks, and the path
// resolution under a root. A mograd::Error is a bad input's expected outcome; a crash, a
// sanitizer report, any other exception, or a path resolved outside the root is the bug.
// Only the serve request code (train/serve/editor_requests.h, request_guard.h): the target
// builds without the tensor kernels and HDF5.
#include <algorithm>
#include <filesystem>
#include <string>
#include <string_view>

#include "tensor/error.h"
#include "train/serve/editor_requests.h"
#include "train/serve/request_guard.h"

namespace mograd::fuzz {

struct ServeReplay {
  std::string errors;    // "<what>: <message>; ..." for each check that rejected the input
  bool escaped = false;  // resolve_under let the input lead out of the root
};

inline ServeReplay replay_serve_request(std::string_view in) {
  using namespace mograd::serve;
  ServeReplay out;
  const auto run = [&](const char* what, auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      out.errors += std::string(what) + ": " + e.what() + "; ";
    }
  };
  static const TakeShape shape{2, {202, 7}, {"inner_lip_vertical", "eyelid_left", "brow_inner_left"}};
  run("edit", [&] { (void)parse_edit_request(in, shape); });
  run("span", [&] { (void)parse_span_request(in, shape); });
  run("fill", [&] { (void)parse_fill_request(in, shape); });
  run("save", [&] { (void)parse_save_request(in, shape); });
  run("open", [&] { (void)parse_open_request(in); });
  run("take", [&] { (void)parse_take_request(in, shape); });
  static const AllowedHosts hosts = allowed_hosts("127.0.0.1", 8080);
  if (const std::string why = check_host(in, hosts); !why.empty()) out.errors += "host: " + why + "; ";
  if (const std::string why = check_origin(in, hosts); !why.empty()) out.errors += "origin: " + why + "; ";
  static const std::filesystem::path root = std::filesystem::canonical(std::filesystem::temp_directory_path());
  run("path", [&] {
    const std::filesystem::path p = resolve_under(root, in);
    out.escaped = std::mismatch(root.begin(), root.end(), p.begin(), p.end()).first != root.end();
  });
  return out;
}

}  // namespace mograd::fuzz
