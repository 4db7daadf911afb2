#pragma once
// What `mograd serve` checks before it reads a request, and where it lets files go.
//
//   Host / Origin   a page served from another site, or a DNS name rebound to 127.0.0.1,
//                   makes the browser send the attacker's host name; only the names the
//                   server was reached by (its bound address, localhost, 127.0.0.1, [::1],
//                   with its port) are accepted, and an Origin, when sent, must be
//                   http://<one of those>.
//   file paths      the user names files relative to the root directory the server was
//                   given; absolute paths, "..", and symbolic links leading out of the root
//                   are refused, and so is anything there that is not a regular file: a
//                   FIFO would block the request until some other process opened its other
//                   end (a save, holding the session, would block every request after it).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace mograd::serve {

struct AllowedHosts {
  std::vector<std::string> names;  // lower-case host names, without the port
  int port = 0;
};

// The names a server bound to `host` (an address or name, as --host gave it) on `port`
// answers to: the host itself, and the loopback names when it is a loopback or wildcard
// address.
AllowedHosts allowed_hosts(const std::string& host, int port);

// "" when the Host header names the server; otherwise why not.
std::string check_host(std::string_view host_header, const AllowedHosts& allowed);
// "" when there is no Origin, or it is http://<an allowed host>:<port>; otherwise why not.
std::string check_origin(std::string_view origin_header, const AllowedHosts& allowed);

// `relative` (as the user typed it) resolved under `root` (an existing directory, absolute
// and canonical); throws mograd::Error "[serve] ..." naming the path when it is empty,
// absolute, climbs out of the root (.., or a symbolic link), or contains a NUL.
std::filesystem::path resolve_under(const std::filesystem::path& root, std::string_view relative);

// Throws mograd::Error "[serve] ..." naming `shown` (the path as the user typed it) when
// `file` exists and is not a regular file (a FIFO, device, socket or directory). Checked
// without opening it: opening a FIFO blocks. A file that does not exist passes (a save
// creates it; an open's reader says it is missing).
void require_regular_file(const std::filesystem::path& file, std::string_view shown);

}  // namespace mograd::serve
