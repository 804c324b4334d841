#include "testbed/link_frame.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace cubeplan::testbed::link {

namespace {

// Little-endian packing, independent of the host's byte order.
struct Writer {
  std::vector<std::uint8_t>& out;
  void u8(std::uint8_t v) { out.push_back(v); }
  void u16(std::uint16_t v) {
    out.push_back(static_cast<std::uint8_t>(v));
    out.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void thrusts(const std::vector<std::uint16_t>& t) {
    if (t.size() > kMaxFans) {
      throw std::invalid_argument("link: more than 64 fans in one message");
    }
    u8(static_cast<std::uint8_t>(t.size()));
    for (std::uint16_t v : t) {
      u16(v);
    }
  }
};

struct Reader {
  std::span<const std::uint8_t> in;
  std::size_t pos = 0;
  bool ok = true;
  bool need(std::size_t n) {
    if (pos + n > in.size()) {
      ok = false;
    }
    return ok;
  }
  std::uint8_t u8() { return need(1) ? in[pos++] : 0; }
  std::uint16_t u16() {
    if (!need(2)) {
      return 0;
    }
    const auto v = static_cast<std::uint16_t>(in[pos] | (in[pos + 1] << 8));
    pos += 2;
    return v;
  }
  std::uint32_t u32() {
    if (!need(4)) {
      return 0;
    }
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      v |= static_cast<std::uint32_t>(in[pos + i]) << (8 * i);
    }
    pos += 4;
    return v;
  }
  std::uint64_t u64() {
    if (!need(8)) {
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) {
      v |= static_cast<std::uint64_t>(in[pos + i]) << (8 * i);
    }
    pos += 8;
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
  std::vector<std::uint16_t> thrusts() {
    const std::uint8_t n = u8();
    std::vector<std::uint16_t> t;
    if (!need(2u * n)) {
      return t;
    }
    t.reserve(n);
    for (int i = 0; i < n; ++i) {
      t.push_back(u16());
    }
    return t;
  }
  bool finished() const { return ok && pos == in.size(); }
};

std::optional<Mode> toMode(std::uint8_t v) {
  if (v > 2) {
    return std::nullopt;
  }
  return static_cast<Mode>(v);
}

bool knownType(std::uint8_t t) {
  switch (static_cast<MessageType>(t)) {
    case MessageType::Heartbeat:
    case MessageType::Arm:
    case MessageType::Disarm:
    case MessageType::Estop:
    case MessageType::Reset:
    case MessageType::FanCmd:
    case MessageType::State:
    case MessageType::Ack:
    case MessageType::Ping:
    case MessageType::Pong:
      return true;
  }
  return false;
}

std::uint32_t crc32Of(const std::uint8_t* data, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), data, static_cast<uInt>(n)));
}

std::uint32_t readU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

}  // namespace

const char* modeName(Mode m) {
  switch (m) {
    case Mode::Safe:
      return "SAFE";
    case Mode::Armed:
      return "ARMED";
    case Mode::Estop:
      return "ESTOP";
  }
  return "?";
}

const char* ackResultName(AckResult r) {
  switch (r) {
    case AckResult::Accepted:
      return "accepted";
    case AckResult::WrongMode:
      return "wrong mode";
    case AckResult::Replay:
      return "replay (seq not above the last accepted)";
    case AckResult::OverRange:
      return "thrust above the fan's maximum";
    case AckResult::WrongFanCount:
      return "wrong fan count";
    case AckResult::Malformed:
      return "malformed payload";
  }
  return "unknown";
}

const char* messageTypeName(MessageType t) {
  switch (t) {
    case MessageType::Heartbeat:
      return "HEARTBEAT";
    case MessageType::Arm:
      return "ARM";
    case MessageType::Disarm:
      return "DISARM";
    case MessageType::Estop:
      return "ESTOP";
    case MessageType::Reset:
      return "RESET";
    case MessageType::FanCmd:
      return "FAN_CMD";
    case MessageType::State:
      return "STATE";
    case MessageType::Ack:
      return "ACK";
    case MessageType::Ping:
      return "PING";
    case MessageType::Pong:
      return "PONG";
  }
  return "?";
}

MessageType messageType(const Message& m) {
  struct V {
    MessageType operator()(const Heartbeat&) const { return MessageType::Heartbeat; }
    MessageType operator()(const Arm&) const { return MessageType::Arm; }
    MessageType operator()(const Disarm&) const { return MessageType::Disarm; }
    MessageType operator()(const Estop&) const { return MessageType::Estop; }
    MessageType operator()(const Reset&) const { return MessageType::Reset; }
    MessageType operator()(const FanCmd&) const { return MessageType::FanCmd; }
    MessageType operator()(const State&) const { return MessageType::State; }
    MessageType operator()(const Ack&) const { return MessageType::Ack; }
    MessageType operator()(const Ping&) const { return MessageType::Ping; }
    MessageType operator()(const Pong&) const { return MessageType::Pong; }
  };
  return std::visit(V{}, m);
}

std::vector<std::uint8_t> encodePayload(const Message& m) {
  std::vector<std::uint8_t> out;
  Writer w{out};
  if (const auto* h = std::get_if<Heartbeat>(&m)) {
    w.u8(static_cast<std::uint8_t>(h->mode));
    w.u32(h->lastSeqReceived);
  } else if (const auto* f = std::get_if<FanCmd>(&m)) {
    w.thrusts(f->thrust);
    w.u16(f->validForMs);
  } else if (const auto* s = std::get_if<State>(&m)) {
    w.u64(s->tUs);
    for (double v : {s->x, s->y, s->theta, s->vx, s->vy, s->omega}) {
      w.f64(v);
    }
    w.u8(static_cast<std::uint8_t>(s->mode));
    w.thrusts(s->thrust);
    w.u32(s->watchdogTrips);
    w.u32(s->crcErrors);
    w.u32(s->rejected);
  } else if (const auto* a = std::get_if<Ack>(&m)) {
    w.u8(static_cast<std::uint8_t>(a->type));
    w.u32(a->seq);
    w.u8(static_cast<std::uint8_t>(a->result));
  } else if (const auto* p = std::get_if<Pong>(&m)) {
    w.u32(p->seq);
    w.u64(p->tUs);
  }
  return out;
}

std::optional<Message> decodePayload(MessageType type, std::span<const std::uint8_t> payload) {
  Reader r{payload};
  Message m;
  switch (type) {
    case MessageType::Heartbeat: {
      const auto mode = toMode(r.u8());
      const std::uint32_t last = r.u32();
      if (!mode) {
        return std::nullopt;
      }
      m = Heartbeat{*mode, last};
      break;
    }
    case MessageType::Arm:
      m = Arm{};
      break;
    case MessageType::Disarm:
      m = Disarm{};
      break;
    case MessageType::Estop:
      m = Estop{};
      break;
    case MessageType::Reset:
      m = Reset{};
      break;
    case MessageType::Ping:
      m = Ping{};
      break;
    case MessageType::FanCmd: {
      FanCmd f;
      f.thrust = r.thrusts();
      f.validForMs = r.u16();
      m = std::move(f);
      break;
    }
    case MessageType::State: {
      State s;
      s.tUs = r.u64();
      s.x = r.f64();
      s.y = r.f64();
      s.theta = r.f64();
      s.vx = r.f64();
      s.vy = r.f64();
      s.omega = r.f64();
      const auto mode = toMode(r.u8());
      s.thrust = r.thrusts();
      s.watchdogTrips = r.u32();
      s.crcErrors = r.u32();
      s.rejected = r.u32();
      if (!mode) {
        return std::nullopt;
      }
      s.mode = *mode;
      m = std::move(s);
      break;
    }
    case MessageType::Ack: {
      Ack a;
      const std::uint8_t t = r.u8();
      a.seq = r.u32();
      const std::uint8_t result = r.u8();
      if (!knownType(t) || result > static_cast<std::uint8_t>(AckResult::Malformed)) {
        return std::nullopt;
      }
      a.type = static_cast<MessageType>(t);
      a.result = static_cast<AckResult>(result);
      m = a;
      break;
    }
    case MessageType::Pong: {
      Pong p;
      p.seq = r.u32();
      p.tUs = r.u64();
      m = p;
      break;
    }
    default:
      return std::nullopt;
  }
  if (!r.finished()) {
    return std::nullopt;
  }
  return m;
}

std::array<std::uint8_t, kTagSize> authenticationTag(const Key& key,
                                                     std::span<const std::uint8_t> data) {
  std::array<std::uint8_t, EVP_MAX_MD_SIZE> mac{};
  unsigned int macLength = 0;
  if (HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(),
           mac.data(), &macLength) == nullptr ||
      macLength < kTagSize) {
    throw std::runtime_error("link: HMAC-SHA256 failed (libcrypto)");
  }
  std::array<std::uint8_t, kTagSize> tag{};
  std::copy_n(mac.begin(), kTagSize, tag.begin());
  return tag;
}

std::vector<std::uint8_t> encodeFrame(const Frame& frame, const Key& key) {
  if (frame.payload.size() > kMaxPayload) {
    throw std::invalid_argument("link: payload of " + std::to_string(frame.payload.size()) +
                                " bytes exceeds 512");
  }
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderSize + frame.payload.size() + kCrcSize + kTagSize);
  out.insert(out.end(), kMagic.begin(), kMagic.end());
  Writer w{out};
  w.u8(kVersion);
  w.u8(static_cast<std::uint8_t>(frame.type));
  w.u8(frame.vehicle);
  w.u8(key.empty() ? std::uint8_t{0} : kFlagTagged);
  w.u32(frame.seq);
  w.u64(frame.tUs);
  w.u16(static_cast<std::uint16_t>(frame.payload.size()));
  out.insert(out.end(), frame.payload.begin(), frame.payload.end());
  const std::size_t covered = out.size();
  w.u32(crc32Of(out.data(), covered));
  if (!key.empty()) {
    const auto tag = authenticationTag(key, std::span(out.data(), covered));
    out.insert(out.end(), tag.begin(), tag.end());
  }
  return out;
}

std::vector<std::uint8_t> encodeMessage(std::uint8_t vehicle, std::uint32_t seq, std::uint64_t tUs,
                                        const Message& m, const Key& key) {
  Frame f;
  f.type = messageType(m);
  f.vehicle = vehicle;
  f.seq = seq;
  f.tUs = tUs;
  f.payload = encodePayload(m);
  return encodeFrame(f, key);
}

Key readKeyFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path + ": cannot read the key file");
  }
  Key key((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!key.empty() && key.back() == '\n') {
    key.pop_back();
    if (!key.empty() && key.back() == '\r') {
      key.pop_back();
    }
  }
  if (key.empty()) {
    throw std::runtime_error(path + ": the key file is empty");
  }
  return key;
}

FrameDecoder::FrameDecoder(Key key) : key_(std::move(key)) {}

void FrameDecoder::feed(std::span<const std::uint8_t> bytes) {
  if (start_ > 0 && start_ >= buffer_.size() / 2) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void FrameDecoder::clear() {
  buffer_.clear();
  start_ = 0;
}

void FrameDecoder::drop(std::size_t n) {
  start_ += n;
  if (start_ >= buffer_.size()) {
    buffer_.clear();
    start_ = 0;
  }
}

std::optional<Frame> FrameDecoder::next() {
  for (;;) {
    const std::size_t avail = buffer_.size() - start_;
    if (avail == 0) {
      return std::nullopt;
    }
    const std::uint8_t* p = buffer_.data() + start_;
    // Compare the magic as far as it is buffered; a partial match waits for more bytes.
    const std::size_t m = std::min<std::size_t>(avail, kMagic.size());
    bool bad = !std::equal(p, p + m, kMagic.begin());
    if (!bad && avail < kHeaderSize) {
      return std::nullopt;
    }
    std::size_t len = 0;
    bool tagged = false;
    if (!bad) {
      const std::uint8_t flags = p[7];
      len = static_cast<std::size_t>(p[20]) | (static_cast<std::size_t>(p[21]) << 8);
      tagged = (flags & kFlagTagged) != 0;
      bad = p[4] != kVersion || (flags & ~kFlagTagged) != 0 || len > kMaxPayload;
    }
    if (!bad) {
      const std::size_t covered = kHeaderSize + len;
      const std::size_t total = covered + kCrcSize + (tagged ? kTagSize : 0);
      if (avail < covered + kCrcSize) {
        return std::nullopt;
      }
      bad = readU32(p + covered) != crc32Of(p, covered);
      if (!bad) {
        if (avail < total) {
          return std::nullopt;
        }
        if (!key_.empty()) {
          bool authentic = false;
          if (tagged) {
            const auto tag = authenticationTag(key_, std::span(p, covered));
            authentic = CRYPTO_memcmp(tag.data(), p + covered + kCrcSize, kTagSize) == 0;
          }
          if (!authentic) {
            ++authFailures_;
            drop(total);
            continue;
          }
        }
        Frame f;
        f.type = static_cast<MessageType>(p[5]);
        f.vehicle = p[6];
        f.flags = p[7];
        f.seq = readU32(p + 8);
        f.tUs = static_cast<std::uint64_t>(readU32(p + 12)) |
                (static_cast<std::uint64_t>(readU32(p + 16)) << 32);
        f.payload.assign(p + kHeaderSize, p + covered);
        drop(total);
        ++framesDecoded_;
        return f;
      }
    }
    // Resynchronise: drop up to the next magic (or a trailing partial one).
    ++crcErrors_;
    const std::uint8_t* end = buffer_.data() + buffer_.size();
    const std::uint8_t* q = p + 1;
    for (; q < end; ++q) {
      q = static_cast<const std::uint8_t*>(
          std::memchr(q, kMagic[0], static_cast<std::size_t>(end - q)));
      if (q == nullptr) {
        q = end;
        break;
      }
      const std::size_t rest =
          std::min<std::size_t>(static_cast<std::size_t>(end - q), kMagic.size());
      if (std::equal(q, q + rest, kMagic.begin())) {
        break;
      }
    }
    drop(static_cast<std::size_t>(q - p));
  }
}

}  // namespace cubeplan::testbed::link
