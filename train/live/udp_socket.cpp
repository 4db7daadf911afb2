#include "train/live/udp_socket.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {

std::string address_text(const sockaddr_in& a) {
  char host[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a.sin_addr, host, sizeof host);
  return fmt::format("{}:{}", host, ntohs(a.sin_port));
}

UdpAddress parse_udp_address(const std::string& spec, const char* what, bool allow_any) {
  const std::size_t colon = spec.rfind(':');
  const std::string host = colon == std::string::npos ? "" : spec.substr(0, colon);
  const std::string port_text = colon == std::string::npos ? spec : spec.substr(colon + 1);
  int port = -1;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc{} || end != port_text.data() + port_text.size() || port < 0 || port > 65535)
    fail("[live] {} {}: expected [ADDRESS:]PORT with a port from 0 to 65535", what, spec);
  if (host.empty() && !allow_any) fail("[live] {} {}: expected HOST:PORT (which machine to send to)", what, spec);
  UdpAddress a;
  a.addr.sin_family = AF_INET;
  a.addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (host.empty()) {
    a.addr.sin_addr.s_addr = htonl(INADDR_ANY);
  } else if (::inet_pton(AF_INET, host.c_str(), &a.addr.sin_addr) != 1) {
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    if (const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &found); rc != 0 || !found)
      fail("[live] {} {}: cannot resolve {}: {}", what, spec, host, ::gai_strerror(rc));
    a.addr.sin_addr = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
    ::freeaddrinfo(found);
  }
  a.text = address_text(a.addr);
  return a;
}

UdpSocket::UdpSocket() {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("[live] cannot open a UDP socket: {}", std::strerror(errno));
}

UdpSocket::~UdpSocket() { ::close(fd_); }

void UdpSocket::bind(const UdpAddress& at) {
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&at.addr), sizeof at.addr) != 0)
    fail("[live] cannot listen on {}: {}{}", at.text, std::strerror(errno),
         errno == EADDRINUSE ? " (another program, perhaps Unreal's Live Link, holds that port: give mograd another "
                               "one and point the phone at it)"
                             : "");
}

UdpAddress UdpSocket::local() const {
  UdpAddress a;
  socklen_t n = sizeof a.addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a.addr), &n);
  a.text = address_text(a.addr);
  return a;
}

std::int64_t UdpSocket::receive(std::span<std::uint8_t> buffer, int timeout_ms, bool* too_long, sockaddr_in* from) {
  pollfd p{fd_, POLLIN, 0};
  const int ready = ::poll(&p, 1, timeout_ms);
  if (ready <= 0) return -1;  // a timeout, or a signal (the caller checks for a stop)
  sockaddr_in src{};
  socklen_t n = sizeof src;
  msghdr msg{};
  iovec iov{buffer.data(), buffer.size()};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_name = &src;
  msg.msg_namelen = n;
  const ssize_t got = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (got < 0) return -1;  // e.g. an ICMP error from an earlier send: nothing to read
  if (too_long) *too_long = (msg.msg_flags & MSG_TRUNC) != 0;
  if (from) *from = src;
  return got;
}

bool UdpSocket::send(std::span<const std::uint8_t> bytes, const UdpAddress& to) {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to.addr),
                             sizeof to.addr);
  return n == static_cast<ssize_t>(bytes.size());
}

}  // namespace mograd
