// POSIX sockets for the drone's transports (socket.hpp).
#include "colibri/ardrone/socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace colibri::ardrone {

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what + ": " + std::strerror(errno)); }

sockaddr* sa(sockaddr_in& a) { return reinterpret_cast<sockaddr*>(&a); }
const sockaddr* sa(const sockaddr_in& a) { return reinterpret_cast<const sockaddr*>(&a); }

// Waits for fd to be readable (or writable); false on timeout.
bool wait_fd(int fd, short events, double timeout_s) {
  pollfd p{fd, events, 0};
  const int ms = timeout_s <= 0 ? 0 : static_cast<int>(std::ceil(timeout_s * 1e3));
  for (;;) {
    const int r = ::poll(&p, 1, ms);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) fail("poll");
  }
}

}  // namespace

Endpoint Endpoint::of(const std::string& host, int port) {
  if (port < 0 || port > 65535) throw std::runtime_error("port " + std::to_string(port) + " out of range");
  Endpoint e;
  e.addr.sin_family = AF_INET;
  e.addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &e.addr.sin_addr) != 1) throw std::runtime_error("not an IPv4 address: " + host);
  return e;
}

std::string Endpoint::str() const {
  char b[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &addr.sin_addr, b, sizeof b);
  return std::string(b) + ":" + std::to_string(ntohs(addr.sin_port));
}

bool Endpoint::operator==(const Endpoint& o) const {
  return addr.sin_addr.s_addr == o.addr.sin_addr.s_addr && addr.sin_port == o.addr.sin_port;
}

UdpSocket::UdpSocket(const std::string& host, int port) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  // No SO_REUSEADDR: UDP has no TIME_WAIT to wait out, and with it Linux lets a second process bind
  // the same port and take some of its datagrams (two emulators on one port base).
  Endpoint e = Endpoint::of(host, port);
  if (::bind(fd_, sa(e.addr), sizeof e.addr) != 0) {
    const int err = errno;
    ::close(fd_);
    errno = err;
    fail("bind UDP " + e.str());
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::send_to(const Endpoint& to, std::span<const std::uint8_t> bytes) {
  if (::sendto(fd_, bytes.data(), bytes.size(), 0, sa(to.addr), sizeof to.addr) < 0 && errno != ECONNREFUSED)
    fail("sendto " + to.str());
}

void UdpSocket::send_to(const Endpoint& to, std::string_view text) {
  send_to(to, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::optional<std::vector<std::uint8_t>> UdpSocket::receive(double timeout_s, Endpoint* from) {
  if (!wait_fd(fd_, POLLIN, timeout_s)) return std::nullopt;
  std::vector<std::uint8_t> b(65536);
  sockaddr_in src{};
  socklen_t len = sizeof src;
  const ssize_t n = ::recvfrom(fd_, b.data(), b.size(), 0, sa(src), &len);
  if (n < 0) {
    if (errno == ECONNREFUSED || errno == EAGAIN || errno == EINTR) return std::nullopt;
    fail("recvfrom");
  }
  b.resize(static_cast<std::size_t>(n));
  if (from) from->addr = src;
  return b;
}

int UdpSocket::port() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd_, sa(a), &len) != 0) fail("getsockname");
  return ntohs(a.sin_port);
}

TcpStream TcpStream::connect(const std::string& host, int port, double timeout_s) {
  const Endpoint e = Endpoint::of(host, port);
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) fail("socket");
  TcpStream s(fd);
  if (::connect(fd, sa(e.addr), sizeof e.addr) != 0) {
    if (errno != EINPROGRESS) fail("connect TCP " + e.str());
    if (!wait_fd(fd, POLLOUT, timeout_s)) throw std::runtime_error("connect TCP " + e.str() + ": timed out");
    int err = 0;
    socklen_t len = sizeof err;
    ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) {
      errno = err;
      fail("connect TCP " + e.str());
    }
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return s;
}

TcpStream::~TcpStream() {
  if (fd_ >= 0) ::close(fd_);
}

TcpStream& TcpStream::operator=(TcpStream&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

bool TcpStream::send_all(std::span<const std::uint8_t> bytes) {
  std::size_t at = 0;
  while (at < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    at += static_cast<std::size_t>(n);
  }
  return true;
}

std::optional<std::vector<std::uint8_t>> TcpStream::receive(std::size_t max, double timeout_s) {
  if (!wait_fd(fd_, POLLIN, timeout_s)) return std::vector<std::uint8_t>{};
  std::vector<std::uint8_t> b(max);
  const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
  if (n <= 0) return std::nullopt;
  b.resize(static_cast<std::size_t>(n));
  return b;
}

TcpListener::TcpListener(const std::string& host, int port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  // SO_REUSEADDR: listen again at once on a port whose last connection is in TIME_WAIT.
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  Endpoint e = Endpoint::of(host, port);
  if (::bind(fd_, sa(e.addr), sizeof e.addr) != 0 || ::listen(fd_, 1) != 0) {
    const int err = errno;
    ::close(fd_);
    errno = err;
    fail("listen TCP " + e.str());
  }
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<TcpStream> TcpListener::accept(double timeout_s) {
  if (!wait_fd(fd_, POLLIN, timeout_s)) return std::nullopt;
  const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd < 0) return std::nullopt;
  return TcpStream(fd);
}

}  // namespace colibri::ardrone
