// Bad clients get a clear HTTP status or close code, and the server goes on serving a
// bystander session that streams across all of them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/client.hpp"
#include "transgesture/transgesture.hpp"

using namespace transgesture;
using namespace transgesture::test;
namespace fs = std::filesystem;

namespace {

const std::string kAuth = "Bearer s3cret";

class Faults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_dir("tg_server_faults", "m");
    model_ = make_test_model(dir_);
  }
  void Start(const std::string& extra) {
    server_.emplace("serve --model '" + model_.string() + "' --port 0 --no-viewer --threads 2 " + extra);
  }
  // A full session through `target`; the number of frames before done (-1 if it failed).
  int Session(const std::string& target, double seconds = 0.5) {
    WsClient ws;
    if (ws.Connect(server_->Port(), target) != 101) return -1;
    const std::string pcm = to_s16le(speech(seconds).samples);
    for (size_t i = 0; i < pcm.size(); i += 4000) ws.SendAudio(pcm.substr(i, 4000));  // < --max-message
    ws.SendText(R"({"type":"end"})");
    const auto msgs = ws.ReadAll();
    if (ws.CloseCode() != 1000 || msgs.empty() || msgs.back().data.find("done") == std::string::npos) return -1;
    return int(msgs.size()) - 1;
  }
  // Connects, sends `text` or `binary`, returns the close code.
  int CloseCodeFor(const std::string& target, const std::string& payload, bool binary, std::string* reason = nullptr) {
    WaitActive(1);  // the last one's slot is free (it is released just after its close)
    WsClient ws;
    EXPECT_EQ(ws.Connect(server_->Port(), target), 101);
    ws.SendTogether({{binary, payload}});  // one write: done before the server can refuse it
    ws.ReadAll();
    if (reason) *reason = ws.CloseReason();
    return ws.CloseCode();
  }
  int ActiveSessions() {
    return nlohmann::json::parse(http_get(server_->Port(), "/v1/stats?token=s3cret").body)["sessions_active"];
  }
  void WaitActive(int n) {  // bounded: 5 s
    for (int i = 0; i < 500 && ActiveSessions() > n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  fs::path dir_, model_;
  std::optional<ServerProcess> server_;
};

TEST_F(Faults, EachBadClientGetsItsCodeAndTheOthersGoOn) {
  Start("--token s3cret --max-message 4096 --max-sessions 3");
  const int port = server_->Port();
  const std::string ok = "/v1/stream?rate=16000&token=s3cret";
  WsClient bystander;
  ASSERT_EQ(bystander.Connect(port, "/v1/stream?rate=16000", 0, kAuth), 101);
  const std::string pcm = to_s16le(speech(3.0).samples);
  size_t sent = 0;
  const auto send_upto = [&](size_t end) {  // in messages under --max-message
    for (; sent < end; sent = std::min(end, sent + 4000)) bystander.SendAudio(pcm.substr(sent, std::min<size_t>(4000, end - sent)));
  };
  const auto feed = [&] { send_upto(std::min(pcm.size(), sent + 8000)); };  // the next 0.25 s

  // HTTP statuses before the upgrade.
  WsClient a, b, c, d, e, f, g;
  EXPECT_EQ(a.Connect(port, "/v1/stream?rate=16000"), 401);                // no token
  EXPECT_EQ(b.Connect(port, "/v1/stream?rate=16000&token=wrong"), 401);    // wrong token
  EXPECT_EQ(c.Connect(port, "/v1/stream?token=s3cret"), 400);              // no rate
  EXPECT_EQ(d.Connect(port, "/v1/stream?rate=abc&token=s3cret"), 400);     // bad rate
  EXPECT_EQ(e.Connect(port, "/v1/stream?rate=10&token=s3cret"), 400);      // rate out of range
  EXPECT_EQ(f.Connect(port, ok + "&format=xml"), 400);
  EXPECT_EQ(g.Connect(port, ok + "&lookahead=7"), 400);
  EXPECT_EQ(http_get(port, "/v1/info").status, 401);
  EXPECT_EQ(http_get(port, "/v1/info", "Bearer nope").status, 401);
  EXPECT_EQ(http_get(port, "/v1/info", kAuth).status, 200);
  EXPECT_EQ(http_get(port, "/healthz").status, 200);  // health checks need no token
  feed();

  // Close codes after the upgrade.
  std::string why;
  EXPECT_EQ(CloseCodeFor(ok, "{not json", false, &why), 1007);
  EXPECT_NE(why.find("JSON"), std::string::npos) << why;
  EXPECT_EQ(CloseCodeFor(ok, R"({"type":"start"})", false), 1008);
  EXPECT_EQ(CloseCodeFor(ok, R"([1,2])", false), 1007);
  EXPECT_EQ(CloseCodeFor(ok, std::string(1001, 'x'), true, &why), 1007);  // odd byte count
  EXPECT_NE(why.find("odd"), std::string::npos) << why;
  EXPECT_EQ(CloseCodeFor(ok, std::string(8192, '\0'), true), 1009);  // over --max-message
  feed();
  {
    WaitActive(1);
    WsClient late;
    ASSERT_EQ(late.Connect(port, ok), 101);
    for (int i = 0; i < 10; ++i) late.SendAudio(pcm.substr(0, 4000));  // frames to write before its done
    // In one write: a loaded client could otherwise be descheduled after `end` for as long as
    // the server takes to finish the session, and find the connection gone.
    late.SendTogether({{false, R"({"type":"end"})"}, {true, std::string(64, '\0')}});
    late.ReadAll();
    EXPECT_EQ(late.CloseCode(), 1008);  // audio after end
  }
  feed();

  // A client that vanishes mid-stream (no close handshake) frees its slot.
  for (int i = 0; i < 3; ++i) {
    WaitActive(1);
    WsClient gone;
    ASSERT_EQ(gone.Connect(port, ok), 101);
    for (size_t k = 0; k < 16000; k += 4000) gone.SendAudio(pcm.substr(k, 4000));  // under --max-message
    gone.Read();  // at least one frame is on its way
    gone.Abort();
  }
  feed();

  // More sessions than --max-sessions: 503 while two more are open beside the bystander.
  WaitActive(1);
  {
    WsClient s1, s2, s3;
    ASSERT_EQ(s1.Connect(port, ok), 101);
    ASSERT_EQ(s2.Connect(port, ok), 101);
    EXPECT_EQ(s3.Connect(port, ok), 503);
  }
  WaitActive(1);
  EXPECT_EQ(ActiveSessions(), 1);  // only the bystander
  EXPECT_GT(Session(ok), 0);       // the slots came back

  // The bystander got every frame of what it sent, then done.
  send_upto(pcm.size());
  bystander.SendText(R"({"type":"end"})");
  const auto msgs = bystander.ReadAll();
  EXPECT_EQ(bystander.CloseCode(), 1000);
  ASSERT_FALSE(msgs.empty());
  EXPECT_EQ(msgs.back().data, R"({"type":"done","frames":)" + std::to_string(msgs.size() - 1) + "}");
  const Generator gen = Generator::Load(model_);
  EXPECT_EQ(int(msgs.size()) - 1, generate(gen, speech(3.0)).motion.num_frames);
  const auto st = nlohmann::json::parse(http_get(port, "/v1/stats", kAuth).body);
  EXPECT_GE(st["sessions_rejected_total"].get<int>(), 1);  // (the test client asks twice for the status)
  EXPECT_GE(st["protocol_errors_total"].get<int>(), 6);
}

TEST_F(Faults, SlowClientIsClosedWith4000AndOthersStream) {
  Start("--max-buffered-frames 16 --slow-timeout 0.3");
  const int port = server_->Port();
  WsClient slow;
  ASSERT_EQ(slow.Connect(port, "/v1/stream?rate=16000", 4096), 101);  // small receive buffer
  slow.SendAudio(to_s16le(speech(20.0).samples));  // 600 frames, far more than the socket buffers hold
  slow.SendText(R"({"type":"end"})");
  EXPECT_GT(Session("/v1/stream?rate=16000"), 0);  // meanwhile another session is served
  for (int i = 0; i < 300; ++i) {                  // wait (bounded) until the server gave up on it
    if (nlohmann::json::parse(http_get(port, "/v1/stats").body)["slow_closes_total"] == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto msgs = slow.ReadAll();
  EXPECT_EQ(slow.CloseCode(), 4000) << slow.CloseReason();
  EXPECT_LT(msgs.size(), 600u);  // it did not get all 600 frames
  EXPECT_EQ(nlohmann::json::parse(http_get(port, "/v1/stats").body)["slow_closes_total"], 1);
  EXPECT_GT(Session("/v1/stream?rate=16000"), 0);
}

}  // namespace
