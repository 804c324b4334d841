// The link's frame and messages: round trips, the streaming decoder's resynchronisation,
// a million corrupted frames, and the HMAC tag.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "testbed/link_frame.hpp"

using namespace cubeplan::testbed::link;

namespace {

std::vector<Message> everyMessage() {
  State s;
  s.tUs = 123456789012345ull;
  s.x = 0.25;
  s.y = -1.5;
  s.theta = 3.0;
  s.vx = 1e-3;
  s.vy = -2e-3;
  s.omega = 0.1;
  s.mode = Mode::Armed;
  s.thrust = {0, 100, 200, 300, 400, 65535};
  s.watchdogTrips = 7;
  s.crcErrors = 8;
  s.rejected = 9;
  return {Heartbeat{Mode::Estop, 42},
          Arm{},
          Disarm{},
          Estop{},
          Reset{},
          FanCmd{{1, 2, 3, 4, 5, 6}, 150},
          s,
          Ack{MessageType::FanCmd, 77, AckResult::OverRange},
          Ping{},
          Pong{99, 1234}};
}

std::vector<std::uint8_t> decodeAll(FrameDecoder& d, std::vector<Frame>* out = nullptr) {
  std::vector<std::uint8_t> types;
  while (auto f = d.next()) {
    types.push_back(static_cast<std::uint8_t>(f->type));
    if (out != nullptr) {
      out->push_back(*f);
    }
  }
  return types;
}

}  // namespace

TEST(LinkFrame, EveryMessageRoundTrips) {
  std::uint32_t seq = 1;
  for (const Message& m : everyMessage()) {
    const auto bytes = encodeMessage(3, seq, 1000ull * seq, m);
    FrameDecoder d;
    d.feed(bytes);
    const auto f = d.next();
    ASSERT_TRUE(f) << messageTypeName(messageType(m));
    EXPECT_EQ(f->type, messageType(m));
    EXPECT_EQ(f->vehicle, 3);
    EXPECT_EQ(f->seq, seq);
    EXPECT_EQ(f->tUs, 1000ull * seq);
    EXPECT_EQ(f->flags, 0);
    const auto back = decodePayload(f->type, f->payload);
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, m);
    EXPECT_FALSE(d.next());
    EXPECT_EQ(d.crcErrors(), 0u);
    ++seq;
  }
}

TEST(LinkFrame, WireLayoutIsTheContract) {
  // HEARTBEAT (mode ARMED, last seq 0x01020304) from vehicle 2, seq 5, t 6 µs.
  const auto b = encodeMessage(2, 5, 6, Heartbeat{Mode::Armed, 0x01020304});
  ASSERT_EQ(b.size(), 22u + 5u + 4u);
  const std::vector<std::uint8_t> head{0x43, 0x50, 0x54, 0x42, 1, 0x01, 2, 0, 5, 0, 0, 0, 6, 0,
                                       0,    0,    0,    0,    0, 0,    5, 0, 1, 4, 3, 2, 1};
  EXPECT_EQ(std::vector<std::uint8_t>(b.begin(), b.begin() + 27), head);
  // CRC-32/ISO-HDLC check value: crc("123456789") = 0xCBF43926 (as zlib computes it);
  // here we check the frame's CRC against a bytewise reference implementation.
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < 27; ++i) {
    crc ^= b[i];
    for (int k = 0; k < 8; ++k) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  crc ^= 0xFFFFFFFFu;
  const std::uint32_t wire =
      b[27] | (b[28] << 8) | (b[29] << 16) | (static_cast<std::uint32_t>(b[30]) << 24);
  EXPECT_EQ(wire, crc);
  // STATE with six fans: 8 + 48 + 1 + 1 + 12 + 12 bytes of payload.
  State s;
  s.thrust.assign(6, 0);
  EXPECT_EQ(encodePayload(s).size(), 82u);
  EXPECT_EQ(encodePayload(FanCmd{{1, 2, 3, 4, 5, 6}, 100}).size(), 15u);
  EXPECT_EQ(encodePayload(Ack{}).size(), 6u);
}

TEST(LinkFrame, MalformedPayloadsAreNotMessages) {
  EXPECT_FALSE(decodePayload(MessageType::Heartbeat, std::vector<std::uint8_t>{0, 1, 2, 3}));
  EXPECT_FALSE(decodePayload(MessageType::Heartbeat, std::vector<std::uint8_t>{3, 0, 0, 0, 0}));
  EXPECT_FALSE(decodePayload(MessageType::Arm, std::vector<std::uint8_t>{0}));
  // FAN_CMD claiming 3 fans but carrying 2.
  EXPECT_FALSE(
      decodePayload(MessageType::FanCmd, std::vector<std::uint8_t>{3, 1, 0, 2, 0, 100, 0}));
  EXPECT_FALSE(decodePayload(static_cast<MessageType>(0x77), {}));
  EXPECT_THROW(encodePayload(FanCmd{std::vector<std::uint16_t>(65, 0), 0}), std::invalid_argument);
  Frame big;
  big.payload.assign(513, 0);
  EXPECT_THROW(encodeFrame(big), std::invalid_argument);
}

TEST(LinkFrame, DecoderReassemblesAByteAtATime) {
  std::vector<std::uint8_t> stream;
  const auto msgs = everyMessage();
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    const auto b = encodeMessage(0, static_cast<std::uint32_t>(i + 1), 0, msgs[i]);
    stream.insert(stream.end(), b.begin(), b.end());
  }
  FrameDecoder d;
  std::vector<Frame> frames;
  for (std::uint8_t byte : stream) {
    d.feed(std::span(&byte, 1));
    decodeAll(d, &frames);
  }
  ASSERT_EQ(frames.size(), msgs.size());
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    EXPECT_EQ(*decodePayload(frames[i].type, frames[i].payload), msgs[i]);
  }
  EXPECT_EQ(d.crcErrors(), 0u);
}

TEST(LinkFrame, GarbageAndABadCrcAreSkippedToTheNextMagic) {
  const auto good = encodeMessage(1, 10, 0, Heartbeat{});
  auto bad = encodeMessage(1, 11, 0, FanCmd{{5, 5}, 0});
  bad[24] ^= 0x10;                                                  // a payload bit: the CRC fails
  std::vector<std::uint8_t> stream{'x', 'C', 'P', 'T', 0x00, 'C'};  // garbage with a false start
  stream.insert(stream.end(), bad.begin(), bad.end());
  stream.insert(stream.end(), good.begin(), good.end());
  FrameDecoder d;
  d.feed(stream);
  std::vector<Frame> frames;
  decodeAll(d, &frames);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].seq, 10u);
  EXPECT_EQ(d.crcErrors(), 2u);  // the garbage, the bad frame
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(LinkFrame, BadVersionFlagsAndLengthResynchronise) {
  const auto good = encodeMessage(0, 1, 0, Ping{});
  for (int field : {4, 7, 21}) {
    auto b = good;
    b[static_cast<std::size_t>(field)] =
        field == 21 ? 0x03 : 0x02;  // version 2, flags bit 1, len 768
    std::vector<std::uint8_t> stream = b;
    stream.insert(stream.end(), good.begin(), good.end());
    FrameDecoder d;
    d.feed(stream);
    std::vector<Frame> frames;
    decodeAll(d, &frames);
    ASSERT_EQ(frames.size(), 1u) << "field " << field;
    EXPECT_EQ(frames[0].type, MessageType::Ping);
    EXPECT_EQ(frames[0].seq, 1u);
    EXPECT_EQ(d.crcErrors(), 1u) << "field " << field;
  }
}

// The acceptance test of the decoder: a million corrupted frames, each followed by a
// valid sentinel frame. Nothing but the sentinels may come out, every sentinel must
// (the decoder resynchronises after each corruption), and nothing crashes.
TEST(LinkFrame, AMillionCorruptedFramesAreNeverAccepted) {
  std::mt19937_64 rng(20261216);
  const auto msgs = everyMessage();
  std::vector<std::vector<std::uint8_t>> frames;
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    frames.push_back(encodeMessage(static_cast<std::uint8_t>(i),
                                   static_cast<std::uint32_t>(1000 + i), i, msgs[i]));
  }
  const auto sentinel = encodeMessage(9, 0xFFFFFFFFu, 0, Heartbeat{Mode::Safe, 1});
  FrameDecoder d;
  constexpr int kTrials = 1'000'000;
  std::uint64_t sentinels = 0;
  std::uint64_t restored = 0;  // a valid frame restored by the following bytes
  std::uint64_t invented = 0;  // a frame that was never sent: must never happen
  std::uint64_t fed = 0;
  const auto tally = [&](const Frame& out) {
    const auto bytes = encodeFrame(out);
    if (bytes == sentinel) {
      ++sentinels;
    } else if (std::find(frames.begin(), frames.end(), bytes) != frames.end()) {
      ++restored;
    } else {
      ++invented;
    }
  };
  std::vector<std::uint8_t> c;
  int kinds[5] = {0, 0, 0, 0, 0};
  for (int trial = 0; trial < kTrials; ++trial) {
    const auto& f = frames[rng() % frames.size()];
    c = f;
    const int kind = static_cast<int>(rng() % 5);
    ++kinds[kind];
    switch (kind) {
      case 0: {  // 1..8 random bit flips anywhere
        const int flips = 1 + static_cast<int>(rng() % 8);
        for (int k = 0; k < flips; ++k) {
          const std::size_t bit = rng() % (c.size() * 8);
          c[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
        }
        break;
      }
      case 1: {  // a burst of 1..32 random bytes overwritten
        const std::size_t len = 1 + rng() % 32;
        const std::size_t at = rng() % c.size();
        for (std::size_t k = at; k < std::min(c.size(), at + len); ++k) {
          c[k] = static_cast<std::uint8_t>(rng());
        }
        break;
      }
      case 2:  // truncated anywhere
        c.resize(rng() % c.size());
        break;
      case 3: {  // spliced: the head of this frame, the tail of another
        const auto& g = frames[rng() % frames.size()];
        const std::size_t cut = 1 + rng() % (c.size() - 1);
        const std::size_t from = 1 + rng() % (g.size() - 1);
        c.resize(cut);
        c.insert(c.end(), g.begin() + static_cast<std::ptrdiff_t>(from), g.end());
        break;
      }
      case 4: {  // a wrong length field (CRC left as it was)
        std::uint16_t len = static_cast<std::uint16_t>(c[20] | (c[21] << 8));
        const std::uint16_t wrong = static_cast<std::uint16_t>(rng() % 1024);
        len = wrong == len ? static_cast<std::uint16_t>(len + 1) : wrong;
        c[20] = static_cast<std::uint8_t>(len);
        c[21] = static_cast<std::uint8_t>(len >> 8);
        break;
      }
    }
    // A corruption that happens to give a valid frame back (a byte overwritten by itself,
    // a splice of two frames that differ only after the cut, ...) is not a corruption.
    if (std::find(frames.begin(), frames.end(), c) != frames.end()) {
      continue;
    }
    d.feed(c);
    d.feed(sentinel);
    ++fed;
    while (auto out = d.next()) {
      tally(*out);
    }
  }
  // The last sentinel may wait behind a corrupted header that claims a long payload:
  // enough further bytes settle it.
  d.feed(std::vector<std::uint8_t>(kMaxFrameSize, 0));
  while (auto out = d.next()) {
    tally(*out);
  }
  EXPECT_EQ(invented, 0u);
  // A corrupted frame can only come out whole when the bytes after it happen to restore
  // what was cut (a truncated frame whose missing CRC byte equals the next byte): then
  // the sentinel may be consumed. Every other sentinel must come out.
  EXPECT_LE(sentinels, fed);
  EXPECT_GE(sentinels + restored, fed);
  EXPECT_LT(restored, static_cast<std::uint64_t>(kTrials) / 1000);
  EXPECT_GT(d.crcErrors(), static_cast<std::uint64_t>(kTrials) / 2);
  for (int k : kinds) {
    EXPECT_GT(k, kTrials / 6);
  }
}

TEST(LinkFrame, WithAKeyOnlyCorrectlyTaggedFramesPass) {
  const Key key{'s', 'e', 'c', 'r', 'e', 't'};
  const Key other{'o', 't', 'h', 'e', 'r'};
  const auto tagged = encodeMessage(0, 1, 0, Arm{}, key);
  EXPECT_EQ(tagged.size(), 22u + 0u + 4u + 16u);
  EXPECT_EQ(tagged[7], kFlagTagged);
  {
    FrameDecoder d(key);
    d.feed(tagged);
    const auto f = d.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->type, MessageType::Arm);
    EXPECT_EQ(d.authFailures(), 0u);
  }
  {  // untagged frame to a keyed receiver: dropped whole; the next one still decodes
    FrameDecoder d(key);
    d.feed(encodeMessage(0, 1, 0, Arm{}));
    d.feed(tagged);
    std::vector<Frame> frames;
    decodeAll(d, &frames);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(d.authFailures(), 1u);
    EXPECT_EQ(d.crcErrors(), 0u);
  }
  {  // tagged with another key, or a tag bit flipped
    FrameDecoder d(key);
    d.feed(encodeMessage(0, 1, 0, Arm{}, other));
    auto flipped = tagged;
    flipped.back() ^= 1;
    d.feed(flipped);
    EXPECT_FALSE(d.next());
    EXPECT_EQ(d.authFailures(), 2u);
  }
  {  // the tag is HMAC-SHA256 of magic … payload, first 16 bytes (RFC 4231 case 2 key)
    const Key jefe{'J', 'e', 'f', 'e'};
    const std::string text = "what do ya want for nothing?";
    const auto tag = authenticationTag(
        jefe, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
    const std::array<std::uint8_t, 16> expected{0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e,
                                                0x6a, 0x04, 0x24, 0x26, 0x08, 0x95, 0x75, 0xc7};
    EXPECT_EQ(tag, expected);
  }
  {  // a receiver without a key accepts a tagged frame (it cannot check the tag)
    FrameDecoder d;
    d.feed(tagged);
    EXPECT_TRUE(d.next());
  }
}
