// libFuzzer target for the link's streaming decoder (cmake --preset fuzz).
//
// Input: byte 0 chooses the key (bit 0: decode with a key) and the chunk size the bytes
// are fed in (bits 1..7); the rest is the received stream. Checks, for every frame the
// decoder returns: its wire bytes occur in the input (the decoder never invents a frame),
// and a payload that decodes as a message encodes back to the same bytes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "testbed/link_frame.hpp"

using namespace cubeplan::testbed::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  const bool keyed = (data[0] & 1) != 0;
  const std::size_t chunk = 1 + (data[0] >> 1);
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  const Key key{'f', 'u', 'z', 'z'};
  FrameDecoder decoder(keyed ? key : Key{});
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    decoder.feed(stream.subspan(at, std::min(chunk, stream.size() - at)));
    while (auto f = decoder.next()) {
      if (f->payload.size() > kMaxPayload) {
        __builtin_trap();
      }
      // Re-encode magic … payload (flags as received) and look for it in the input; with
      // the key, the whole frame with its tag.
      auto bytes = encodeFrame(*f, keyed ? key : Key{});
      if (!keyed) {
        bytes[7] = f->flags;
        bytes.resize(kHeaderSize + f->payload.size());
      }
      const auto found = std::search(stream.begin(), stream.end(), bytes.begin(), bytes.end());
      if (found == stream.end()) {
        __builtin_trap();
      }
      if (const auto m = decodePayload(f->type, f->payload)) {
        if (encodePayload(*m) != f->payload) {
          __builtin_trap();
        }
      }
    }
  }
  return 0;
}
