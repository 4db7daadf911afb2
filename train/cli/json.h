#pragma once
// One flat JSON object per line, for scripts and CI (`--json` on eval, bench, gradcheck, info).
#include <string>
#include <string_view>

namespace mograd {

class JsonLine {
 public:
  JsonLine& field(std::string_view key, std::string_view value);
  JsonLine& field(std::string_view key, const char* value) { return field(key, std::string_view(value)); }
  JsonLine& field(std::string_view key, double value);  // NaN and infinities become null
  JsonLine& field(std::string_view key, long long value);
  JsonLine& field(std::string_view key, int value) { return field(key, static_cast<long long>(value)); }
  JsonLine& field(std::string_view key, bool value);
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void key(std::string_view k);
  std::string body_;
};

std::string json_escape(std::string_view s);

}  // namespace mograd
