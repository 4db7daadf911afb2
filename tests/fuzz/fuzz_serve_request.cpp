// libFuzzer target: what `mograd serve` parses of a request (train/serve/editor_requests.h,
// request_guard.h) on raw bytes: each JSON body parser against a fixed take, the Host and
// Origin checks, and the path resolution under a root. The seeds (corpus/serve_request) are
// request bodies and headers the page sends, and near misses.
// A mograd::Error is the expected outcome for a bad body; anything else is a bug.
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "tensor/error.h"
#include "train/serve/editor_requests.h"
#include "train/serve/request_guard.h"

namespace {

template <class F>
void rejected_or_accepted(F&& f) {
  try {
    f();
  } catch (const mograd::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mograd::serve;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  static const TakeShape shape{2, {202, 7}, {"inner_lip_vertical", "eyelid_left", "brow_inner_left"}};
  rejected_or_accepted([&] { (void)parse_edit_request(in, shape); });
  rejected_or_accepted([&] { (void)parse_span_request(in, shape); });
  rejected_or_accepted([&] { (void)parse_fill_request(in, shape); });
  rejected_or_accepted([&] { (void)parse_save_request(in, shape); });
  rejected_or_accepted([&] { (void)parse_open_request(in); });
  rejected_or_accepted([&] { (void)parse_take_request(in, shape); });
  static const AllowedHosts hosts = allowed_hosts("127.0.0.1", 8080);
  (void)check_host(in, hosts);
  (void)check_origin(in, hosts);
  static const std::filesystem::path root = std::filesystem::canonical(std::filesystem::temp_directory_path());
  rejected_or_accepted([&] {
    const std::filesystem::path p = resolve_under(root, in);
    const auto [r, f] = std::mismatch(root.begin(), root.end(), p.begin(), p.end());
    if (r != root.end()) __builtin_trap();  // a path out of the root was let through
  });
  return 0;
}
