// The server's own WebSocket framing (ws_frame.cpp, ws_loop.cpp) on the wire, through a raw TCP
// socket and hand-made masked frames: what Beast's client never sends. A fragmented message with
// a ping between its fragments, frames in the same write as the upgrade request, a client-side
// close mid-stream, unmasked frames, a header announcing too big a message, a silent client.
// Every read waits at most a few seconds: a wrong server fails the test, never hangs it.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>

#include <nlohmann/json.hpp>

#include "server/client.hpp"

using namespace transgesture;
using namespace transgesture::test;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kWait = std::chrono::seconds(5);  // the bound of every wait

// One client frame, masked unless told otherwise (lengths of 7, 16 and 64 bits).
std::string frame(int op, const std::string& payload, bool fin = true, bool masked = true) {
  std::string f(1, char((fin ? 0x80 : 0) | op));
  const uint64_t n = payload.size();
  const char m = masked ? char(0x80) : 0;
  if (n < 126) {
    f += char(m | char(n));
  } else if (n < 65536) {
    f += char(m | 126), f += char(n >> 8), f += char(n & 0xFF);
  } else {
    f += char(m | 127);
    for (int s = 56; s >= 0; s -= 8) f += char((n >> s) & 0xFF);
  }
  if (!masked) return f + payload;
  const char key[4] = {char(0xA5), 0x3C, 0x0F, char(0xE1)};
  f.append(key, 4);
  for (size_t i = 0; i < n; ++i) f += char(payload[i] ^ key[i % 4]);
  return f;
}
std::string close_frame(uint16_t code) { return frame(8, {char(code >> 8), char(code & 0xFF)}); }
const std::string kEnd = frame(1, R"({"type":"end"})");

// A blocking-free client socket: upgrade by hand, then whole server frames or EOF, each
// within kWait.
class RawWs {
 public:
  struct Frame {
    int op = -1;  // -1: the server closed the TCP connection (or kWait passed)
    std::string payload;
    int Code() const { return payload.size() >= 2 ? (uint8_t(payload[0]) << 8) | uint8_t(payload[1]) : 1005; }
  };
  RawWs(int port, const std::string& target, const std::string& early = {}) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("connect");
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    Send("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
         "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n" + early);
    size_t end;
    while ((end = in_.find("\r\n\r\n")) == std::string::npos)
      if (!fill(Clock::now() + kWait)) throw std::runtime_error("no upgrade response");
    status_ = in_.substr(0, in_.find("\r\n"));
    in_.erase(0, end + 4);
  }
  ~RawWs() { Close(); }
  const std::string& Status() const { return status_; }
  void Send(const std::string& bytes) {
    for (size_t off = 0; off < bytes.size();) {
      const ssize_t n = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("send");
      off += size_t(n);
    }
  }
  Frame Next() {
    const auto until = Clock::now() + kWait;
    for (;;) {
      if (in_.size() >= 2) {
        const auto* p = reinterpret_cast<const unsigned char*>(in_.data());
        EXPECT_EQ(p[1] & 0x80, 0) << "server frames are not masked";
        EXPECT_TRUE(p[0] & 0x80) << "the server sends one frame per message";
        size_t head = 2;
        uint64_t n = p[1] & 0x7F;
        if (n >= 126) head = n == 126 ? 4 : 10;
        if (in_.size() >= head) {
          if (head > 2) n = 0;
          for (size_t i = 2; i < head; ++i) n = (n << 8) | p[i];
          if (in_.size() >= head + n) {
            Frame f{p[0] & 0x0F, in_.substr(head, size_t(n))};
            in_.erase(0, head + size_t(n));
            return f;
          }
        }
      }
      if (!fill(until)) return {};
    }
  }
  // Frames up to the server's close frame (inclusive, last), or up to EOF.
  std::vector<Frame> UntilClose() {
    std::vector<Frame> v;
    do v.push_back(Next());
    while (v.back().op != 8 && v.back().op != -1);
    return v;
  }
  // True when the server ends the TCP connection within kWait (what it sends first is dropped).
  bool ServerEnds() {
    const auto until = Clock::now() + kWait;
    while (fill(until)) in_.clear();
    return eof_;
  }
  // True when nothing at all arrives (no frame, no EOF) for `d`.
  bool QuietFor(std::chrono::milliseconds d) {
    pollfd p{fd_, POLLIN, 0};
    return in_.empty() && ::poll(&p, 1, int(d.count())) == 0;
  }
  void Close() {
    if (fd_ >= 0) ::close(fd_), fd_ = -1;
  }

 private:
  bool fill(Clock::time_point until) {  // false on EOF, error or timeout
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
    pollfd p{fd_, POLLIN, 0};
    if (left <= 0 || ::poll(&p, 1, int(left)) <= 0) return false;
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return eof_ = n == 0, false;
    in_.append(buf, size_t(n));
    return true;
  }
  int fd_ = -1;
  std::string in_, status_;
  bool eof_ = false;
};

// What a session sent: its frames' payloads, the done count, its pongs and close code.
struct Outcome {
  std::vector<std::string> frames, pongs;
  int done = -1, close = -1;
};
Outcome outcome(const std::vector<RawWs::Frame>& fs) {
  Outcome o;
  for (const auto& f : fs) {
    if (f.op == 2) o.frames.push_back(f.payload);
    if (f.op == 10) o.pongs.push_back(f.payload);
    if (f.op == 1) o.done = nlohmann::json::parse(f.payload).value("frames", -2);
    if (f.op == 8) o.close = f.Code();
  }
  return o;
}

class WsWire : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_dir("tg_server_wire", "m");
    server_.emplace("serve --model '" + make_test_model(dir_).string() +
                    "' --host 127.0.0.1 --port 0 --no-viewer --threads 2 --max-message 65536");
    pcm_ = to_s16le(speech(1.0).samples);  // 32000 bytes: one message
  }
  int Port() const { return server_->Port(); }
  int Active() { return nlohmann::json::parse(http_get(Port(), "/v1/stats").body)["sessions_active"]; }
  bool WaitActive(int n) {  // bounded by kWait
    for (const auto until = Clock::now() + kWait; Clock::now() < until;) {
      if (Active() == n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  Outcome Whole() {  // the reference: the audio in one frame, then end
    RawWs ws(Port(), kTarget);
    ws.Send(frame(2, pcm_) + kEnd);
    return outcome(ws.UntilClose());
  }
  static constexpr const char* kTarget = "/v1/stream?rate=16000&format=f32";
  fs::path dir_;
  std::optional<ServerProcess> server_;
  std::string pcm_;
};

TEST_F(WsWire, FragmentedAudioWithAPingBetweenEqualsTheWholeMessage) {
  const Outcome whole = Whole();
  ASSERT_GT(whole.frames.size(), 20u);
  EXPECT_EQ(whole.done, int(whole.frames.size()));
  EXPECT_EQ(whole.close, 1000);

  RawWs ws(Port(), kTarget);
  ASSERT_NE(ws.Status().find(" 101 "), std::string::npos) << ws.Status();
  // Odd cuts: a fragment need not hold whole samples.
  ws.Send(frame(2, pcm_.substr(0, 10001), false));
  ws.Send(frame(0, pcm_.substr(10001, 10002), false) + frame(9, "are you there?"));
  ws.Send(frame(0, pcm_.substr(20003), true) + kEnd);
  const Outcome frag = outcome(ws.UntilClose());
  EXPECT_EQ(frag.pongs, std::vector<std::string>{"are you there?"});
  EXPECT_EQ(frag.frames.size(), whole.frames.size());
  EXPECT_EQ(frag.done, whole.done);
  EXPECT_TRUE(frag.frames == whole.frames) << "the frames differ from those of the whole message";
  EXPECT_EQ(frag.close, 1000);
}

TEST_F(WsWire, FramesSentWithTheUpgradeRequestAreNotLost) {
  const Outcome whole = Whole();
  RawWs ws(Port(), kTarget, frame(9, "early") + frame(2, pcm_) + kEnd);
  ASSERT_NE(ws.Status().find(" 101 "), std::string::npos) << ws.Status();
  const Outcome early = outcome(ws.UntilClose());
  EXPECT_EQ(early.pongs, std::vector<std::string>{"early"});
  EXPECT_EQ(early.frames.size(), whole.frames.size());
  EXPECT_EQ(early.done, whole.done);
  EXPECT_EQ(early.close, 1000);
}

TEST_F(WsWire, ClientCloseMidStreamIsAnsweredAndTheServerEndsTheConnection) {
  RawWs ws(Port(), kTarget);
  ws.Send(frame(2, pcm_));  // no end: the session is still streaming
  RawWs::Frame f = ws.Next();
  ASSERT_EQ(f.op, 2) << "a first frame";
  ws.Send(close_frame(1000));
  do f = ws.Next();
  while (f.op == 2);  // frames already on their way
  EXPECT_EQ(f.op, 8);
  EXPECT_EQ(f.Code(), 1000);
  EXPECT_TRUE(ws.ServerEnds()) << "the server must close the TCP connection after the handshake";
  EXPECT_TRUE(WaitActive(0));
}

TEST_F(WsWire, UnmaskedFrameGets1002) {
  RawWs ws(Port(), kTarget);
  ws.Send(frame(2, pcm_.substr(0, 64), true, false));
  const auto fs = ws.UntilClose();
  ASSERT_EQ(fs.back().op, 8);
  EXPECT_EQ(fs.back().Code(), 1002);
  EXPECT_TRUE(ws.ServerEnds());
}

TEST_F(WsWire, HeaderAnnouncingTooBigAMessageGets1009BeforeItsPayload) {
  for (const uint64_t n : {uint64_t(65537), uint64_t(1) << 40}) {
    SCOPED_TRACE(n);
    RawWs ws(Port(), kTarget);
    std::string head = {char(0x82), char(0x80 | 127)};
    for (int s = 56; s >= 0; s -= 8) head += char((n >> s) & 0xFF);
    ws.Send(head + "\x01\x02\x03\x04");  // the mask key; not one byte of the payload
    const auto fs = ws.UntilClose();
    ASSERT_EQ(fs.back().op, 8);
    EXPECT_EQ(fs.back().Code(), 1009);
    EXPECT_TRUE(ws.ServerEnds());
  }
  // Fragments that add up to more than --max-message are too big as well.
  RawWs ws(Port(), kTarget);
  ws.Send(frame(2, pcm_, false) + frame(0, pcm_, false) + frame(0, pcm_, false));  // 96000 bytes
  const auto fs = ws.UntilClose();
  ASSERT_EQ(fs.back().op, 8);
  EXPECT_EQ(fs.back().Code(), 1009);
  EXPECT_TRUE(ws.ServerEnds()) << "a failed connection need not wait for the client's close";
}

TEST_F(WsWire, SilentClientStaysOpenAndItsSlotIsFreedWhenItGoes) {
  RawWs ws(Port(), kTarget);
  ASSERT_NE(ws.Status().find(" 101 "), std::string::npos) << ws.Status();
  EXPECT_TRUE(ws.QuietFor(std::chrono::milliseconds(1200))) << "closed or sent something unasked";
  EXPECT_EQ(Active(), 1);
  ws.Send(frame(9, "still"));  // and it still answers
  const RawWs::Frame f = ws.Next();
  EXPECT_EQ(f.op, 10);
  EXPECT_EQ(f.payload, "still");
  ws.Close();  // no close handshake: the TCP connection just ends
  EXPECT_TRUE(WaitActive(0));
}

}  // namespace
