#pragma once
// A connected socket as Boost.Beast's SyncReadStream / SyncWriteStream, with what Asio's
// blocking sockets lack: every wait bounded (the connection's idle time), a wait for the next
// request that gives up when the server stops, and a check whether the peer has gone while a
// reply is being made.
#include <atomic>
#include <cerrno>
#include <chrono>
#include <system_error>

#include <boost/asio/buffer.hpp>
#include <boost/asio/error.hpp>
#include <boost/system/system_error.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace thead::core {

class FdStream {
 public:
  /// Takes the socket (closes it when it goes). idle: the longest a read or write waits.
  FdStream(int fd, std::chrono::milliseconds idle, const std::atomic<bool>& stopping)
      : fd_(fd), idle_(idle), stopping_(stopping) {}
  ~FdStream() { ::close(fd_); }
  FdStream(const FdStream&) = delete;
  FdStream& operator=(const FdStream&) = delete;

  /// While true (between requests), a read gives up as soon as the server is stopping.
  void setBetweenRequests(bool between) { betweenRequests_ = between; }

  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& buffers, boost::system::error_code& ec) {
    ec = {};
    auto b = firstNonEmpty<boost::asio::mutable_buffer>(buffers);
    if (b.size() == 0) return 0;
    if (!wait(POLLIN, ec)) return 0;
    const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
    if (n == 0) ec = boost::asio::error::eof;
    if (n < 0) ec = boost::system::error_code(errno, boost::system::system_category());
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& buffers) {
    boost::system::error_code ec;
    const std::size_t n = read_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }

  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& buffers, boost::system::error_code& ec) {
    ec = {};
    auto b = firstNonEmpty<boost::asio::const_buffer>(buffers);
    if (b.size() == 0) return 0;
    if (!wait(POLLOUT, ec)) return 0;
    const ssize_t n = ::send(fd_, b.data(), b.size(), MSG_NOSIGNAL);
    if (n < 0) ec = boost::system::error_code(errno, boost::system::system_category());
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& buffers) {
    boost::system::error_code ec;
    const std::size_t n = write_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }

  /// After a reply sent before its request was read whole (413): stops sending, then reads and
  /// drops what the client still sends (up to 1 MiB, 1 s), so that closing does not reset the
  /// connection before the client has read the reply.
  void lingerAndClose() {
    ::shutdown(fd_, SHUT_WR);
    char sink[4096];
    size_t dropped = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (dropped < (1u << 20) && std::chrono::steady_clock::now() < until) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const ssize_t n = ::recv(fd_, sink, sizeof sink, 0);
      if (n <= 0) break;
      dropped += static_cast<size_t>(n);
    }
  }

  /// Whether the peer has closed the connection (or it broke); bytes it sent meanwhile (a
  /// pipelined request) are left to be read.
  bool peerGone() const {
    char c;
    const ssize_t n = ::recv(fd_, &c, 1, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0) return true;
    return n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR;
  }

 private:
  template <class Buffer, class Buffers>
  static Buffer firstNonEmpty(const Buffers& buffers) {
    for (auto it = boost::asio::buffer_sequence_begin(buffers); it != boost::asio::buffer_sequence_end(buffers); ++it)
      if (Buffer(*it).size() > 0) return Buffer(*it);
    return Buffer();
  }

  /// Waits for the socket to be ready for `events`, in slices so that a stop is seen.
  bool wait(short events, boost::system::error_code& ec) {
    const auto until = std::chrono::steady_clock::now() + idle_;
    for (;;) {
      if (betweenRequests_ && stopping_.load()) {
        ec = boost::asio::error::operation_aborted;
        return false;
      }
      pollfd p{fd_, events, 0};
      const int r = ::poll(&p, 1, 100);
      if (r > 0) return true;
      if (r < 0 && errno != EINTR) {
        ec = boost::system::error_code(errno, boost::system::system_category());
        return false;
      }
      if (std::chrono::steady_clock::now() > until) {
        ec = boost::asio::error::timed_out;
        return false;
      }
    }
  }

  int fd_;
  std::chrono::milliseconds idle_;
  const std::atomic<bool>& stopping_;
  bool betweenRequests_ = true;
};

}  // namespace thead::core
