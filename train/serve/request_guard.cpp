#include "train/serve/request_guard.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <sys/stat.h>

#include "tensor/error.h"
#include "train/io/file_kind.h"

namespace mograd::serve {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool is_loopback_or_any(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host == "0.0.0.0" || host == "::";
}

// "name:port" or "[v6]:port" → name (lower case, v6 without brackets) and port; false when
// it is not of that form.
bool split_host_port(std::string_view text, std::string& name, int& port) {
  std::size_t colon;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') return false;
    name = lower(text.substr(1, close - 1));
    colon = close + 1;
  } else {
    colon = text.rfind(':');
    if (colon == std::string_view::npos) return false;
    name = lower(text.substr(0, colon));
    if (name.find(':') != std::string::npos) return false;
  }
  const std::string_view digits = text.substr(colon + 1);
  if (digits.empty() || digits.size() > 5) return false;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  return ec == std::errc() && end == digits.data() + digits.size();
}

bool allowed(const AllowedHosts& hosts, const std::string& name, int port) {
  return port == hosts.port && std::find(hosts.names.begin(), hosts.names.end(), name) != hosts.names.end();
}

}  // namespace

AllowedHosts allowed_hosts(const std::string& host, int port) {
  AllowedHosts a;
  a.port = port;
  a.names.push_back(lower(host));
  if (is_loopback_or_any(lower(host)))
    for (const char* n : {"127.0.0.1", "localhost", "::1"}) a.names.emplace_back(n);
  return a;
}

std::string check_host(std::string_view host_header, const AllowedHosts& hosts) {
  std::string name;
  int port = 0;
  // A browser always sends the port when it is not 80; a missing one is refused too, so that
  // a rebound name on port 80 cannot pass either.
  if (!split_host_port(host_header, name, port))
    return "the Host header must be host:port (got '" + std::string(host_header.substr(0, 100)) + "')";
  if (!allowed(hosts, name, port))
    return "this server answers only to its own address (Host '" + std::string(host_header.substr(0, 100)) + "')";
  return "";
}

std::string check_origin(std::string_view origin, const AllowedHosts& hosts) {
  if (origin.empty()) return "";
  constexpr std::string_view scheme = "http://";
  std::string name;
  int port = 0;
  if (origin.substr(0, scheme.size()) != scheme || !split_host_port(origin.substr(scheme.size()), name, port) ||
      !allowed(hosts, name, port))
    return "requests from other sites are refused (Origin '" + std::string(origin.substr(0, 100)) + "')";
  return "";
}

std::filesystem::path resolve_under(const std::filesystem::path& root, std::string_view relative) {
  namespace fs = std::filesystem;
  const std::string shown(relative.substr(0, 200));
  if (relative.empty()) fail("[serve] no file name given");
  if (relative.find('\0') != std::string_view::npos) fail("[serve] a file name contains a NUL byte");
  const fs::path rel(relative);
  if (rel.is_absolute() || rel.has_root_name() || rel.has_root_directory())
    fail("[serve] '{}' is an absolute path; name files relative to the served directory {}", shown, root.string());
  for (const fs::path& part : rel)
    if (part == "..") fail("[serve] '{}' climbs out of the served directory {} ('..')", shown, root.string());
  // The existing part of the path, with its symbolic links resolved, must stay in the root
  // (weakly_canonical resolves what exists and appends the rest).
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(root / rel, ec);
  if (ec) fail("[serve] '{}': {}", shown, ec.message());
  const auto [r, f] = std::mismatch(root.begin(), root.end(), full.begin(), full.end());
  if (r != root.end()) fail("[serve] '{}' leads out of the served directory {}", shown, root.string());
  return full;
}

void require_regular_file(const std::filesystem::path& file, std::string_view shown) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return;
  fail("[serve] '{}' is {}: the editor opens and saves regular files only", shown.substr(0, 200), file_kind(st.st_mode));
}

}  // namespace mograd::serve
