// The server's RFC 6455 framing on its own: client frames in any split, fragments with control
// frames between them, the length forms, and every malformed frame closed with its code.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/ws_frame.hpp"

namespace transgesture::server {
namespace {

// A client frame: masked with `key`, the length in the shortest form.
std::string client_frame(int op, const std::string& payload, bool fin = true, uint32_t key = 0x37fa213d) {
  std::string f;
  f.push_back(char((fin ? 0x80 : 0) | op));
  const size_t n = payload.size();
  if (n < 126) {
    f.push_back(char(0x80 | n));
  } else if (n < 65536) {
    f.push_back(char(0x80 | 126)), f.push_back(char(n >> 8)), f.push_back(char(n & 0xFF));
  } else {
    f.push_back(char(0x80 | 127));
    for (int s = 56; s >= 0; s -= 8) f.push_back(char((uint64_t(n) >> s) & 0xFF));
  }
  const char k[4] = {char(key >> 24), char(key >> 16), char(key >> 8), char(key)};
  f.append(k, 4);
  for (size_t i = 0; i < n; ++i) f.push_back(char(payload[i] ^ k[i & 3]));
  return f;
}

std::vector<WsEvent> events(WsParser& p) {
  std::vector<WsEvent> out;
  for (WsEvent e = p.Next(); e.kind != WsEvent::kNone; e = p.Next()) out.push_back(e);
  return out;
}

TEST(WsFrame, MessagesArriveWholeHoweverTheBytesAreSplit) {
  const std::string audio(300, '\x11'), big(70000, 'b');
  const std::string wire = client_frame(2, audio) + client_frame(1, R"({"type":"end"})") + client_frame(2, big);
  WsParser p(1 << 20);
  std::vector<std::string> got;
  for (char c : wire) {  // one byte at a time: every header form is cut at every place
    p.Feed(&c, 1);
    for (const WsEvent& e : events(p)) {
      ASSERT_EQ(e.kind, WsEvent::kMessage);
      got.push_back((e.text ? "t:" : "b:") + std::string(e.payload));
    }
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], "b:" + audio);
  EXPECT_EQ(got[1], R"(t:{"type":"end"})");
  EXPECT_EQ(got[2], "b:" + big);
  EXPECT_EQ(p.Buffered(), 0u);
}

TEST(WsFrame, FragmentsJoinAroundAPing) {
  WsParser p(1 << 20);
  const std::string wire = client_frame(1, "{\"ty", false) + client_frame(9, "hi") + client_frame(0, "pe\":", false) +
                           client_frame(0, "\"end\"}", true);
  p.Feed(wire.data(), wire.size());
  const auto e = events(p);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].kind, WsEvent::kPing);
  EXPECT_EQ(e[0].payload, "hi");
  EXPECT_EQ(e[1].kind, WsEvent::kMessage);
  EXPECT_TRUE(e[1].text);
  EXPECT_EQ(e[1].payload, R"({"type":"end"})");
}

TEST(WsFrame, AMillionEmptyFragmentsAreOneMessage) {  // no recursion per fragment (its stack)
  std::string wire = client_frame(2, "ab", false);
  const std::string empty = client_frame(0, "", false);
  for (int i = 0; i < 1000000; ++i) wire += empty;
  wire += client_frame(0, "cd", true);
  WsParser p(1 << 20);
  p.Feed(wire.data(), wire.size());
  const auto ev = events(p);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, WsEvent::kMessage);
  EXPECT_EQ(ev[0].payload, "abcd");
}

TEST(WsFrame, CloseCarriesCodeAndReasonAndEndsParsing) {
  WsParser p(1 << 20);
  const std::string wire = client_frame(8, std::string("\x03\xe8", 2) + "bye") + client_frame(2, "xx");
  p.Feed(wire.data(), wire.size());
  const auto e = events(p);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].kind, WsEvent::kClose);
  EXPECT_EQ(e[0].code, 1000);
  EXPECT_EQ(e[0].reason, "bye");
  WsParser q(100);
  const std::string empty = client_frame(8, "");
  q.Feed(empty.data(), empty.size());
  EXPECT_EQ(q.Next().code, 1005);
}

TEST(WsFrame, MalformedFramesGetTheirCloseCode) {
  std::string unmasked = client_frame(2, "ab");
  unmasked[1] = char(unmasked[1] & 0x7F);
  std::string reserved = client_frame(2, "ab");
  reserved[0] = char(reserved[0] | 0x40);
  const std::string too_big_header = client_frame(2, std::string(200, 'x')).substr(0, 8);  // no payload yet
  const struct {
    std::string wire;
    uint16_t code;
  } cases[] = {
      {unmasked, 1002},
      {reserved, 1002},
      {client_frame(3, "ab"), 1002},                                            // unknown data opcode
      {client_frame(11, ""), 1002},                                             // unknown control opcode
      {client_frame(0, "ab"), 1002},                                            // continuation first
      {client_frame(1, "a", false) + client_frame(2, "b"), 1002},               // new message inside one
      {client_frame(9, std::string(126, 'p')), 1002},                           // control frame > 125 bytes
      {client_frame(9, "p", false), 1002},                                      // fragmented control frame
      {client_frame(8, "\x03"), 1002},                                          // close of one byte
      {client_frame(8, std::string("\x03\xed", 2)), 1002},                      // 1005 is not for the wire
      {too_big_header, 1009},                                                   // refused before the payload
      {client_frame(2, std::string(60, 'x'), false) + client_frame(0, std::string(60, 'y')), 1009},
  };
  for (const auto& c : cases) {
    WsParser p(100);
    p.Feed(c.wire.data(), c.wire.size());
    const WsEvent e = p.Next();
    EXPECT_EQ(e.kind, WsEvent::kError) << c.wire.size();
    EXPECT_EQ(e.code, c.code) << e.reason;
    EXPECT_FALSE(e.reason.empty());
    EXPECT_EQ(p.Next().kind, WsEvent::kNone);  // nothing after an error
  }
}

TEST(WsFrame, ServerFramesUseTheShortestLength) {
  for (const size_t n : {0u, 125u, 126u, 65535u, 65536u}) {
    std::string out;
    ws_append_frame(out, WsOp::kBinary, std::string(n, 'z'));
    const size_t head = n < 126 ? 2 : n < 65536 ? 4 : 10;
    ASSERT_EQ(out.size(), head + n) << n;
    EXPECT_EQ(uint8_t(out[0]), 0x82);
    EXPECT_EQ(uint8_t(out[1]) & 0x80, 0) << "server frames are not masked";
  }
  std::string close;
  ws_append_close(close, 4000, std::string(200, 'r'));
  EXPECT_EQ(close.size(), 2 + 2 + 123u);  // control frames carry at most 125 bytes
  EXPECT_EQ(uint8_t(close[2]) << 8 | uint8_t(close[3]), 4000);
}

}  // namespace
}  // namespace transgesture::server
