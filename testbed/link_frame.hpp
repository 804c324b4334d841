#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

/// The vehicle link's wire format, version 1 (docs/link-protocol.md): little-endian
/// frames `magic "CPTB" | version | type | vehicle | flags | seq u32 | t_us u64 | len u16 |
/// payload | crc u32 [| tag 16]`, the CRC-32 (ISO-HDLC, zlib's crc32) and the optional
/// HMAC-SHA256 tag (first 16 bytes) both over magic … payload.
namespace cubeplan::testbed::link {

inline constexpr std::array<std::uint8_t, 4> kMagic{0x43, 0x50, 0x54, 0x42};  // "CPTB"
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 22;  ///< magic … len
inline constexpr std::size_t kMaxPayload = 512;
inline constexpr std::size_t kCrcSize = 4;
inline constexpr std::size_t kTagSize = 16;
inline constexpr std::size_t kMaxFrameSize = kHeaderSize + kMaxPayload + kCrcSize + kTagSize;
inline constexpr std::uint8_t kFlagTagged = 0x01;
inline constexpr std::uint8_t kAllVehicles = 255;
/// At most this many fans in FAN_CMD and STATE (a u8 count; STATE's payload must fit 512).
inline constexpr std::size_t kMaxFans = 64;

enum class MessageType : std::uint8_t {
  Heartbeat = 0x01,
  Arm = 0x02,
  Disarm = 0x03,
  Estop = 0x04,
  Reset = 0x05,
  FanCmd = 0x10,
  State = 0x20,
  Ack = 0x30,
  // Added by CubePlan (same frame): a round-trip probe the vehicle answers in any mode.
  Ping = 0x40,
  Pong = 0x41,
};

/// The vehicle's mode as HEARTBEAT and STATE carry it.
enum class Mode : std::uint8_t { Safe = 0, Armed = 1, Estop = 2 };
const char* modeName(Mode m);

/// ACK result codes (0: accepted; the others name why a frame was not acted on).
enum class AckResult : std::uint8_t {
  Accepted = 0,
  WrongMode = 1,      ///< ARM outside SAFE, FAN_CMD outside ARMED, RESET outside ESTOP
  Replay = 2,         ///< seq not above the last accepted one
  OverRange = 3,      ///< a thrust above the fan's maximum
  WrongFanCount = 4,  ///< n differs from the vehicle's fan count
  Malformed = 5,      ///< payload length does not match the type, or not a ground message
};
const char* ackResultName(AckResult r);

// ---- message payloads -------------------------------------------------------------

struct Heartbeat {
  Mode mode = Mode::Safe;
  std::uint32_t lastSeqReceived = 0;
  bool operator==(const Heartbeat&) const = default;
};
struct Arm {
  bool operator==(const Arm&) const = default;
};
struct Disarm {
  bool operator==(const Disarm&) const = default;
};
struct Estop {
  bool operator==(const Estop&) const = default;
};
struct Reset {
  bool operator==(const Reset&) const = default;
};
/// Thrust set-points in 0.01 mN per fan, held for at most validForMs milliseconds (0: held
/// until the next command or the watchdog).
struct FanCmd {
  std::vector<std::uint16_t> thrust;
  std::uint16_t validForMs = 0;
  bool operator==(const FanCmd&) const = default;
};
/// The vehicle's telemetry: pose and rates in the table frame (m, rad, m/s, rad/s), mode,
/// the thrust applied to each fan (0.01 mN) and the vehicle's counters.
struct State {
  std::uint64_t tUs = 0;
  double x = 0, y = 0, theta = 0, vx = 0, vy = 0, omega = 0;
  Mode mode = Mode::Safe;
  std::vector<std::uint16_t> thrust;
  std::uint32_t watchdogTrips = 0;
  std::uint32_t crcErrors = 0;
  std::uint32_t rejected = 0;
  bool operator==(const State&) const = default;
};
struct Ack {
  MessageType type = MessageType::Heartbeat;
  std::uint32_t seq = 0;
  AckResult result = AckResult::Accepted;
  bool operator==(const Ack&) const = default;
};
struct Ping {
  bool operator==(const Ping&) const = default;
};
/// The answer to a PING: its seq and t_us echoed.
struct Pong {
  std::uint32_t seq = 0;
  std::uint64_t tUs = 0;
  bool operator==(const Pong&) const = default;
};

using Message = std::variant<Heartbeat, Arm, Disarm, Estop, Reset, FanCmd, State, Ack, Ping, Pong>;
MessageType messageType(const Message& m);
const char* messageTypeName(MessageType t);

/// One frame's header fields and its raw payload.
struct Frame {
  MessageType type = MessageType::Heartbeat;
  std::uint8_t vehicle = 0;
  std::uint8_t flags = 0;
  std::uint32_t seq = 0;
  std::uint64_t tUs = 0;
  std::vector<std::uint8_t> payload;
  bool operator==(const Frame&) const = default;
};

/// The pre-shared key of the HMAC tag (any length; empty: no key).
using Key = std::vector<std::uint8_t>;

/// The payload bytes of `m`; throws std::invalid_argument for more than kMaxFans fans.
std::vector<std::uint8_t> encodePayload(const Message& m);
/// Decodes `payload` as a message of `type`; nullopt when its length does not match the
/// type (or n does not match it), or the type or a mode is unknown.
std::optional<Message> decodePayload(MessageType type, std::span<const std::uint8_t> payload);

/// The bytes on the wire for `frame`. With a non-empty key the tag is appended and flags
/// bit 0 set; without, bit 0 is cleared. Throws std::invalid_argument for a payload above
/// kMaxPayload.
std::vector<std::uint8_t> encodeFrame(const Frame& frame, const Key& key = {});
/// Frame and payload together.
std::vector<std::uint8_t> encodeMessage(std::uint8_t vehicle, std::uint32_t seq, std::uint64_t tUs,
                                        const Message& m, const Key& key = {});

/// The first 16 bytes of HMAC-SHA256(key, data) (libcrypto).
std::array<std::uint8_t, kTagSize> authenticationTag(const Key& key,
                                                     std::span<const std::uint8_t> data);

/// Reads a key file: its bytes, with one trailing newline removed; throws
/// std::runtime_error naming the file when it cannot be read or is empty.
Key readKeyFile(const std::string& path);

/// A streaming decoder: bytes in, whole valid frames out. On a bad magic, version, flags,
/// length or CRC it drops bytes up to the next magic and counts one CRC error; with a key
/// set, a frame without a tag or with a wrong one is dropped whole and counted in
/// authFailures. It never returns a frame that failed a check. Not thread-safe: one
/// decoder per receiving thread.
class FrameDecoder {
 public:
  explicit FrameDecoder(Key key = {});
  /// Appends received bytes.
  void feed(std::span<const std::uint8_t> bytes);
  /// The next complete valid frame, or nullopt when the buffered bytes hold none yet.
  std::optional<Frame> next();
  std::uint64_t crcErrors() const { return crcErrors_; }
  std::uint64_t authFailures() const { return authFailures_; }
  std::uint64_t framesDecoded() const { return framesDecoded_; }
  std::size_t buffered() const { return buffer_.size() - start_; }
  /// Forgets buffered bytes (the counters stay), e.g. on a new connection.
  void clear();

 private:
  void drop(std::size_t n);
  Key key_;
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;
  std::uint64_t crcErrors_ = 0;
  std::uint64_t authFailures_ = 0;
  std::uint64_t framesDecoded_ = 0;
};

}  // namespace cubeplan::testbed::link
