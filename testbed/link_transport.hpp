#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

/// The byte streams the vehicle link runs over: TCP (MRPT's CClientTCPSocket with
/// TCP_NODELAY), a serial line (MRPT's CSerialPort) and an in-process loopback for tests.
/// No MRPT type appears here.
namespace cubeplan::testbed::link {

/// Thrown when a connection cannot be made (connect timeout, refused, no such port);
/// what() names the address.
struct LinkError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A bidirectional byte stream.
///
/// Thread-safety contract: one thread at a time calls receive(); any thread may call
/// send() and close() concurrently with it and with each other (send() calls are
/// serialised, so one call's bytes are never interleaved with another's). After close()
/// (by either end of the stream, or a transport error) open() is false, send() returns
/// false and receive() returns 0 at once.
class Transport {
 public:
  virtual ~Transport() = default;
  /// Writes all of `bytes`; false if the stream is closed or the write fails (then the
  /// stream is closed).
  virtual bool send(std::span<const std::uint8_t> bytes) = 0;
  /// Waits up to `timeout` for bytes and copies what is there (at most buffer.size());
  /// 0 on timeout or when closed.
  virtual std::size_t receive(std::span<std::uint8_t> buffer,
                              std::chrono::milliseconds timeout) = 0;
  virtual bool open() const = 0;
  virtual void close() = 0;
  /// The peer, for messages and logs ("tcp 127.0.0.1:5760", "serial /dev/ttyUSB0", ...).
  virtual std::string describe() const = 0;
};

/// Connects over TCP (TCP_NODELAY set) within `timeout`; throws LinkError naming
/// host:port when it cannot. The process ignores SIGPIPE from then on (a write to a
/// peer that went away then fails instead of ending the process).
std::unique_ptr<Transport> connectTcp(const std::string& host, std::uint16_t port,
                                      std::chrono::milliseconds timeout);

/// Parses "HOST:PORT" (PORT 1..65535); throws std::invalid_argument naming the text.
std::pair<std::string, std::uint16_t> parseHostPort(const std::string& text);

/// A listening TCP socket (MRPT's CServerTCPSocket). Thread-safety: one thread calls accept().
class TcpListener {
 public:
  /// Listens on address:port (port 0 is not supported by MRPT's server socket; pick one).
  /// Throws LinkError naming the address when it cannot.
  TcpListener(std::uint16_t port, const std::string& address = "127.0.0.1");
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  /// The next connection (TCP_NODELAY set), or nullptr when none came within `timeout`.
  std::unique_ptr<Transport> accept(std::chrono::milliseconds timeout);
  std::uint16_t port() const { return port_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t port_;
};

/// Opens a serial line (8N1, no flow control) at `baud`; throws LinkError naming the
/// device when it cannot.
std::unique_ptr<Transport> openSerial(const std::string& device, int baud);

/// Two connected in-process ends: what one sends the other receives. close() on either
/// closes both.
std::pair<std::unique_ptr<Transport>, std::unique_ptr<Transport>> makeLoopbackPair();

}  // namespace cubeplan::testbed::link
