// The drone's transports over POSIX sockets: UDP for AT commands and navdata, TCP for video.
// Thin RAII wrappers; every failure is a std::runtime_error naming the call and the address.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace colibri::ardrone {

/// An IPv4 address and port.
struct Endpoint {
  sockaddr_in addr{};
  static Endpoint of(const std::string& host, int port);  ///< dotted quad; throws std::runtime_error
  std::string str() const;
  bool operator==(const Endpoint& o) const;
};

class UdpSocket {
 public:
  /// Bound to host:port (port 0: any free one).
  UdpSocket(const std::string& host, int port);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  void send_to(const Endpoint& to, std::span<const std::uint8_t> bytes);
  /// A text datagram (AT commands), its bytes as they are.
  void send_to(const Endpoint& to, std::string_view text);
  /// Waits up to timeout_s for a datagram; empty on timeout. `from` gets the sender.
  std::optional<std::vector<std::uint8_t>> receive(double timeout_s, Endpoint* from = nullptr);
  int port() const;

 private:
  int fd_ = -1;
};

class TcpStream {
 public:
  explicit TcpStream(int fd) : fd_(fd) {}
  /// Connects to host:port within timeout_s; throws std::runtime_error.
  static TcpStream connect(const std::string& host, int port, double timeout_s);
  ~TcpStream();
  TcpStream(TcpStream&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  TcpStream& operator=(TcpStream&& o) noexcept;
  TcpStream(const TcpStream&) = delete;
  /// Sends all bytes; false when the peer has gone.
  bool send_all(std::span<const std::uint8_t> bytes);
  /// Up to `max` bytes within timeout_s: empty on timeout, nullopt when the peer closed.
  std::optional<std::vector<std::uint8_t>> receive(std::size_t max, double timeout_s);

 private:
  int fd_ = -1;
};

class TcpListener {
 public:
  TcpListener(const std::string& host, int port);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  /// A connection within timeout_s, if one came.
  std::optional<TcpStream> accept(double timeout_s);

 private:
  int fd_ = -1;
};

}  // namespace colibri::ardrone
