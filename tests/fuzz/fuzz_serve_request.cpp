// libFuzzer target: what `mograd serve` parses of a request, on raw bytes (replay_serve.h).
// The seeds (corpus/serve_request) are request bodies and headers the page sends, and near
// misses.
#include <cstdint>
#include <string_view>

#include "tests/fuzz/replay_serve.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  if (mograd::fuzz::replay_serve_request(in).escaped) __builtin_trap();  // a path out of the root was let through
  return 0;
}
