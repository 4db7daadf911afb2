#pragma once
// The operating system's UDP sockets (IPv4), as a live session needs them: bound to a
// listening address, waiting for a datagram with a timeout, sending to one address.
#include <netinet/in.h>

#include <cstdint>
#include <span>
#include <string>

namespace mograd {

struct UdpAddress {
  sockaddr_in addr{};
  std::string text;  // "127.0.0.1:11111"
};

// "PORT", "ADDR:PORT" or "HOST:PORT" (a name is resolved, IPv4). `what` names the option
// in errors. With `allow_any`, a bare port means every interface (0.0.0.0).
UdpAddress parse_udp_address(const std::string& spec, const char* what, bool allow_any);

class UdpSocket {
 public:
  UdpSocket();  // unbound (for sending)
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  void bind(const UdpAddress& at);
  // The address bound (the port the system chose for port 0).
  UdpAddress local() const;
  // Waits up to `timeout_ms` for a datagram; its length (truncated to buffer's size, which
  // is how an oversized one is seen: `*too_long` is set), or -1 when none came.
  std::int64_t receive(std::span<std::uint8_t> buffer, int timeout_ms, bool* too_long = nullptr,
                       sockaddr_in* from = nullptr);
  // True when the datagram was handed to the system.
  bool send(std::span<const std::uint8_t> bytes, const UdpAddress& to);

 private:
  int fd_ = -1;
};

std::string address_text(const sockaddr_in& a);

}  // namespace mograd
