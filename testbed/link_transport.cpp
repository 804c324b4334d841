#include "testbed/link_transport.hpp"

#include <mrpt/comms/CClientTCPSocket.h>
#include <mrpt/comms/CSerialPort.h>
#include <mrpt/comms/CServerTCPSocket.h>

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <mutex>
#include <shared_mutex>

namespace cubeplan::testbed::link {

namespace {

// MRPT's writeAsync uses send() without MSG_NOSIGNAL: a peer that has gone away would
// end the process with SIGPIPE. Ignore it (once) unless the program installed a handler.
void ignoreSigpipe() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction current {};
    if (sigaction(SIGPIPE, nullptr, &current) == 0 && current.sa_handler == SIG_DFL) {
      std::signal(SIGPIPE, SIG_IGN);
    }
  });
}

constexpr int kWriteTimeoutMs = 500;

// The socket's descriptor (a protected member of CClientTCPSocket, read through a
// pointer to member of a derived class). MRPT 2.5's writeAsync loops forever once the
// peer has gone (send() failing with EPIPE is retried, never reported), so frames are
// written with send(MSG_NOSIGNAL) on the descriptor; connect, accept, reads and
// TCP_NODELAY stay MRPT's.
struct SocketDescriptor : mrpt::comms::CClientTCPSocket {
  static int of(mrpt::comms::CClientTCPSocket& s) { return s.*(&SocketDescriptor::m_hSock); }
};

bool sendAll(int fd, std::span<const std::uint8_t> bytes) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(kWriteTimeoutMs);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t k =
        ::send(fd, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (k > 0) {
      done += static_cast<std::size_t>(k);
      continue;
    }
    if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        return false;
      }
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, static_cast<int>(left.count()));
      continue;
    }
    return false;
  }
  return true;
}

// TCP through MRPT. receive() and send() hold the socket lock shared (reading and writing
// one socket from two threads is fine); close() holds it exclusively, so it waits for a
// receive() in progress (at most its timeout) before the socket is closed.
class TcpTransport final : public Transport {
 public:
  TcpTransport(std::unique_ptr<mrpt::comms::CClientTCPSocket> socket, std::string peer)
      : socket_(std::move(socket)), peer_(std::move(peer)) {
    socket_->setTCPNoDelay(1);
    open_ = socket_->isConnected();
  }
  ~TcpTransport() override { close(); }

  bool send(std::span<const std::uint8_t> bytes) override {
    std::shared_lock lock(socketMutex_);
    std::lock_guard sendLock(sendMutex_);
    if (!open_) {
      return false;
    }
    const int fd = SocketDescriptor::of(*socket_);
    const bool ok = fd >= 0 && sendAll(fd, bytes);
    if (!ok) {
      open_ = false;  // the socket itself is closed by close() or the destructor
    }
    return ok;
  }

  std::size_t receive(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override {
    std::shared_lock lock(socketMutex_);
    if (!open_) {
      return 0;
    }
    std::size_t n = 0;
    try {
      n = socket_->readAsync(buffer.data(), buffer.size(), static_cast<int>(timeout.count()), 0);
    } catch (const std::exception&) {
      open_ = false;
      return 0;
    }
    if (!socket_->isConnected()) {
      open_ = false;  // the peer closed the connection (readAsync closed the socket)
    }
    return n;
  }

  bool open() const override { return open_; }

  void close() override {
    open_ = false;
    std::unique_lock lock(socketMutex_);
    if (socket_) {
      socket_->close();
    }
  }

  std::string describe() const override { return "tcp " + peer_; }

 private:
  std::shared_mutex socketMutex_;
  std::mutex sendMutex_;
  std::unique_ptr<mrpt::comms::CClientTCPSocket> socket_;
  std::string peer_;
  std::atomic<bool> open_{false};
};

class SerialTransport final : public Transport {
 public:
  SerialTransport(std::unique_ptr<mrpt::comms::CSerialPort> port, std::string device)
      : port_(std::move(port)), device_(std::move(device)), open_(port_->isOpen()) {}
  ~SerialTransport() override { close(); }

  bool send(std::span<const std::uint8_t> bytes) override {
    std::shared_lock lock(portMutex_);
    std::lock_guard sendLock(sendMutex_);
    if (!open_) {
      return false;
    }
    try {
      std::size_t done = 0;
      while (done < bytes.size()) {
        const std::size_t n = port_->Write(bytes.data() + done, bytes.size() - done);
        if (n == 0) {
          open_ = false;
          return false;
        }
        done += n;
      }
    } catch (const std::exception&) {
      open_ = false;
      return false;
    }
    return true;
  }

  std::size_t receive(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override {
    std::shared_lock lock(portMutex_);
    if (!open_ || buffer.empty()) {
      return 0;
    }
    try {
      // CSerialPort::Read waits for all it is asked for until its total timeout: wait up
      // to `timeout` for one byte, then take what else is already there (about 1 ms).
      port_->setTimeouts(0, 0, static_cast<int>(timeout.count()), 0, 0);
      std::size_t n = port_->Read(buffer.data(), 1);
      if (n == 1 && buffer.size() > 1) {
        port_->setTimeouts(0, 0, 0, 0, 0);
        n += port_->Read(buffer.data() + 1, buffer.size() - 1);
      }
      if (!port_->isOpen()) {
        open_ = false;
      }
      return n;
    } catch (const std::exception&) {
      open_ = false;
      return 0;
    }
  }

  bool open() const override { return open_; }
  void close() override {
    open_ = false;
    std::unique_lock lock(portMutex_);
    if (port_ && port_->isOpen()) {
      port_->close();
    }
  }
  std::string describe() const override { return "serial " + device_; }

 private:
  std::shared_mutex portMutex_;
  std::mutex sendMutex_;
  std::unique_ptr<mrpt::comms::CSerialPort> port_;
  std::string device_;
  std::atomic<bool> open_{false};
};

// The in-process loopback: two byte queues under one mutex.
struct LoopbackShared {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::uint8_t> queue[2];  // queue[i]: bytes end i will receive
  bool closed = false;
};

class LoopbackTransport final : public Transport {
 public:
  LoopbackTransport(std::shared_ptr<LoopbackShared> shared, int side)
      : shared_(std::move(shared)), side_(side) {}
  ~LoopbackTransport() override { close(); }

  bool send(std::span<const std::uint8_t> bytes) override {
    {
      std::lock_guard lock(shared_->mutex);
      if (shared_->closed) {
        return false;
      }
      auto& q = shared_->queue[1 - side_];
      q.insert(q.end(), bytes.begin(), bytes.end());
    }
    shared_->changed.notify_all();
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override {
    std::unique_lock lock(shared_->mutex);
    auto& q = shared_->queue[side_];
    shared_->changed.wait_for(lock, timeout, [&] { return shared_->closed || !q.empty(); });
    if (shared_->closed) {
      return 0;
    }
    const std::size_t n = std::min(buffer.size(), q.size());
    std::copy_n(q.begin(), n, buffer.begin());
    q.erase(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(n));
    return n;
  }
  bool open() const override {
    std::lock_guard lock(shared_->mutex);
    return !shared_->closed;
  }
  void close() override {
    {
      std::lock_guard lock(shared_->mutex);
      shared_->closed = true;
    }
    shared_->changed.notify_all();
  }
  std::string describe() const override { return "loopback"; }

 private:
  std::shared_ptr<LoopbackShared> shared_;
  int side_;
};

}  // namespace

std::unique_ptr<Transport> connectTcp(const std::string& host, std::uint16_t port,
                                      std::chrono::milliseconds timeout) {
  ignoreSigpipe();
  const std::string peer = host + ":" + std::to_string(port);
  auto socket = std::make_unique<mrpt::comms::CClientTCPSocket>();
  try {
    socket->connect(host, port, static_cast<unsigned int>(std::max<long long>(1, timeout.count())));
  } catch (const std::exception& e) {
    throw LinkError(peer + ": cannot connect within " + std::to_string(timeout.count()) + " ms");
  }
  if (!socket->isConnected()) {
    throw LinkError(peer + ": cannot connect");
  }
  return std::make_unique<TcpTransport>(std::move(socket), peer);
}

std::pair<std::string, std::uint16_t> parseHostPort(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size()) {
    throw std::invalid_argument("'" + text + "' is not HOST:PORT");
  }
  const std::string portText = text.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(portText.c_str(), &end, 10);
  if (end == portText.c_str() || *end != '\0' || port < 1 || port > 65535) {
    throw std::invalid_argument("'" + text + "': the port must be 1..65535");
  }
  return {text.substr(0, colon), static_cast<std::uint16_t>(port)};
}

struct TcpListener::Impl {
  std::unique_ptr<mrpt::comms::CServerTCPSocket> server;
  std::string address;
};

TcpListener::TcpListener(std::uint16_t port, const std::string& address)
    : impl_(std::make_unique<Impl>()), port_(port) {
  ignoreSigpipe();
  impl_->address = address + ":" + std::to_string(port);
  try {
    impl_->server =
        std::make_unique<mrpt::comms::CServerTCPSocket>(port, address, 4, mrpt::system::LVL_ERROR);
  } catch (const std::exception&) {
    throw LinkError(impl_->address + ": cannot listen");
  }
  if (!impl_->server->isListening()) {
    throw LinkError(impl_->address + ": cannot listen");
  }
}

TcpListener::~TcpListener() = default;

std::unique_ptr<Transport> TcpListener::accept(std::chrono::milliseconds timeout) {
  std::unique_ptr<mrpt::comms::CClientTCPSocket> socket;
  try {
    socket = impl_->server->accept(static_cast<int>(timeout.count()));
  } catch (const std::exception&) {
    return nullptr;
  }
  if (!socket) {
    return nullptr;
  }
  return std::make_unique<TcpTransport>(std::move(socket), "client of " + impl_->address);
}

std::unique_ptr<Transport> openSerial(const std::string& device, int baud) {
  auto port = std::make_unique<mrpt::comms::CSerialPort>();
  try {
    port->open(device);
    port->setConfig(baud, 0, 8, 1, false);
  } catch (const std::exception&) {
    throw LinkError(device + ": cannot open the serial line at " + std::to_string(baud) + " baud");
  }
  return std::make_unique<SerialTransport>(std::move(port), device);
}

std::pair<std::unique_ptr<Transport>, std::unique_ptr<Transport>> makeLoopbackPair() {
  auto shared = std::make_shared<LoopbackShared>();
  return {std::make_unique<LoopbackTransport>(shared, 0),
          std::make_unique<LoopbackTransport>(shared, 1)};
}

}  // namespace cubeplan::testbed::link
