#pragma once
// The editor's page (train/serve/web/), built into the program by train/serve/embed_web.cmake
// so that `mograd serve` works offline and from any directory.
#include <string_view>
#include <vector>

namespace mograd::serve {

struct WebAsset {
  std::string_view path;          // "/", "/editor.js", ...
  std::string_view content_type;  // "text/html; charset=utf-8", ...
  std::string_view body;
};

const std::vector<WebAsset>& web_assets();

}  // namespace mograd::serve
