// libFuzzer harness for the server's WebSocket frame parser: any bytes, fed in two pieces at
// a split the input chooses, must give events or one error, never a crash or a message over the limit.
#include <cstddef>
#include <cstdint>

#include "server/ws_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t split = data[0] % size;
  const char* p = reinterpret_cast<const char*>(data) + 1;
  const size_t n = size - 1;
  transgesture::server::WsParser parser(4096);
  const auto drain = [&] {
    for (auto e = parser.Next(); e.kind != transgesture::server::WsEvent::kNone; e = parser.Next()) {
      if (e.kind == transgesture::server::WsEvent::kMessage && e.payload.size() > 4096) __builtin_trap();
      if (e.kind == transgesture::server::WsEvent::kError && e.code != 1002 && e.code != 1009) __builtin_trap();
    }
  };
  parser.Feed(p, split < n ? split : n);
  drain();
  if (split < n) parser.Feed(p + split, n - split);
  drain();
  return 0;
}
