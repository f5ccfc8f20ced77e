// VMC per session (`serve --vmc-allow`): a session that asks with ?vmc=HOST:PORT gets every
// frame it receives over the WebSocket also sent to a loopback receiver as VMC bundles, the
// same bytes `stream --vmc` sends for the same audio; targets outside the allow-list get 403
// before the upgrade (malformed: 400) and other sessions never notice.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"
#include "retarget/vmc_receiver.hpp"
#include "server/client.hpp"
#include "server/vmc_allow.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;
using namespace transgesture::test;
namespace fs = std::filesystem;

namespace {

// A model whose random weights make visible motion (so equal bundles mean equal poses).
fs::path moving_model(const fs::path& dir) {
  ModelConfig c;
  c.hidden = 32;
  ModelBundle mb = untrained_model(c, 5);
  mb.output_stats.scale.assign(mb.output_stats.scale.size(), 0.4);
  save_model(dir / "m.safetensors", mb);
  return dir / "m.safetensors";
}

// Audio, then end; the session's frame count (every message but done), checking done and 1000.
size_t stream_all(WsClient& ws, const std::string& pcm) {
  for (size_t i = 0; i < pcm.size(); i += 3200) ws.SendAudio(pcm.substr(i, 3200));
  ws.SendText(R"({"type":"end"})");
  const auto msgs = ws.ReadAll();
  EXPECT_EQ(ws.CloseCode(), 1000);
  if (msgs.empty()) return 0;
  EXPECT_EQ(msgs.back().data, R"({"type":"done","frames":)" + std::to_string(msgs.size() - 1) + "}");
  return msgs.size() - 1;
}

asio::ip::address ip(const char* s) { return asio::ip::make_address(s); }

}  // namespace

TEST(VmcAllow, EntriesAndMatching) {
  using server::VmcAllowList;
  const VmcAllowList lo = VmcAllowList::Parse("loopback");
  EXPECT_TRUE(lo.Allows(ip("127.0.0.1"), 39539));
  EXPECT_TRUE(lo.Allows(ip("127.8.9.10"), 1));
  EXPECT_TRUE(lo.Allows(ip("::1"), 5));
  EXPECT_TRUE(lo.Allows(ip("::ffff:127.0.0.1"), 5));  // v4-mapped compares as IPv4
  EXPECT_FALSE(lo.Allows(ip("10.0.0.1"), 39539));
  EXPECT_FALSE(lo.Allows(ip("::2"), 39539));
  const VmcAllowList l = VmcAllowList::Parse("10.0.0.5:39539,192.168.1.2:*,[fd00::7]:40000,loopback:41000");
  EXPECT_TRUE(l.Allows(ip("10.0.0.5"), 39539));
  EXPECT_FALSE(l.Allows(ip("10.0.0.5"), 39540));
  EXPECT_TRUE(l.Allows(ip("::ffff:10.0.0.5"), 39539));
  EXPECT_TRUE(l.Allows(ip("192.168.1.2"), 1234));
  EXPECT_FALSE(l.Allows(ip("192.168.1.3"), 1234));
  EXPECT_TRUE(l.Allows(ip("fd00::7"), 40000));
  EXPECT_FALSE(l.Allows(ip("fd00::7"), 40001));
  EXPECT_TRUE(l.Allows(ip("127.0.0.1"), 41000));
  EXPECT_FALSE(l.Allows(ip("127.0.0.1"), 41001));
  EXPECT_TRUE(VmcAllowList::Parse("").Empty());
  EXPECT_FALSE(VmcAllowList::Parse("").Allows(ip("127.0.0.1"), 39539));
  for (const char* bad : {"10.0.0.5", "host.lan:39539", "10.0.0.5:0", "10.0.0.5:70000", "10.0.0.5:x", "::1:39539",
                          "[::1", "[::1]x", "[::1]:", "[::1]", "loopback:", "10.0.0.5:39539,", ",loopback",
                          "loopback,,10.0.0.5:*", "300.1.1.1:5"}) {
    try {
      VmcAllowList::Parse(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--vmc-allow"), std::string::npos) << e.what();
    }
  }
  std::string why;
  EXPECT_TRUE(server::parse_vmc_target("127.0.0.1:40000", why));
  EXPECT_EQ(server::parse_vmc_target("[::1]", why)->endpoint.port, kVmcDefaultPort);
  EXPECT_FALSE(server::parse_vmc_target("localhost:40000", why));
  EXPECT_NE(why.find("IP address"), std::string::npos) << why;
  EXPECT_FALSE(server::parse_vmc_target("127.0.0.1:", why));
}

TEST(VmcSessions, FramesGoToTheTargetAsStreamVmcSendsThem) {
  const fs::path d = fresh_dir("tg_server_vmc", "same");
  const fs::path model = moving_model(d);
  const std::string pcm = to_s16le(speech(1.5).samples);
  std::ofstream(d / "a.raw", std::ios::binary).write(pcm.data(), std::streamsize(pcm.size()));

  Receiver by_stream;
  const std::string cmd = std::string("'") + TG_CLI_PATH + "' stream --model '" + model.string() +
                          "' --vmc 127.0.0.1:" + std::to_string(by_stream.Port()) + " < '" + (d / "a.raw").string() +
                          "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto expect = by_stream.Stop();
  ASSERT_GT(expect.size(), 40u);

  Receiver rx;
  const std::string to = "127.0.0.1:" + std::to_string(rx.Port());
  ServerProcess server("serve --model '" + model.string() + "' --port 0 --no-viewer --threads 2 --vmc-allow " + to);
  const auto info = nlohmann::json::parse(http_get(server.Port(), "/v1/info").body);
  EXPECT_TRUE(info.at("vmc").at("enabled").get<bool>());
  EXPECT_GE(info.at("vmc").at("bones").size(), 20u);
  WsClient ws;
  ASSERT_EQ(ws.Connect(server.Port(), "/v1/stream?rate=16000&vmc=" + to), 101);
  const size_t frames = stream_all(ws, pcm);
  const auto got = rx.Stop();
  const auto stats = nlohmann::json::parse(http_get(server.Port(), "/v1/stats").body);
  EXPECT_EQ(stats.at("vmc_sessions_total").get<int>(), 1);
  EXPECT_EQ(stats.at("vmc_bundles_total").get<size_t>(), frames);  // the server sent every one
  EXPECT_EQ(stats.at("vmc_dropped_total").get<int>(), 0);
  ASSERT_EQ(frames, expect.size());
  ASSERT_EQ(got.size(), frames);  // one bundle per frame, none lost on loopback, in order
  size_t differ = 0;
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k], expect[k]) << "bundle " << k;
    differ += got[k] != got[0];
    std::vector<char> b = got[k];
    const VmcFrame f = decode_bundle(b);
    EXPECT_NEAR(f.time, k / 30.0, 1e-4);
    EXPECT_EQ(f.ok, 1);
    EXPECT_GE(f.bones.size(), 20u);
  }
  EXPECT_GT(differ, got.size() / 2);  // the pose moves: equal bytes are a real comparison
}

TEST(VmcSessions, TargetsOutsideTheAllowListAreRefusedAndOthersKeepWorking) {
  const fs::path d = fresh_dir("tg_server_vmc", "refuse");
  const fs::path model = make_test_model(d);
  const std::string pcm = to_s16le(speech(1.0).samples);
  ServerProcess server("serve --model '" + model.string() + "' --port 0 --no-viewer --threads 1 " +
                       "--vmc-allow 127.0.0.1:40000,[::1]:*");
  WsClient bystander;
  ASSERT_EQ(bystander.Connect(server.Port(), "/v1/stream?rate=16000"), 101);
  bystander.SendAudio(pcm.substr(0, pcm.size() / 2));
  const std::string base = "/v1/stream?rate=16000&vmc=";
  for (const char* target : {"127.0.0.1:40001", "10.1.2.3:40000", "127.0.0.2:40000", "127.0.0.1"}) {
    WsClient ws;
    EXPECT_EQ(ws.Connect(server.Port(), base + target), 403) << target;
  }
  for (const char* target : {"localhost:40000", "127.0.0.1:0", "127.0.0.1:x", "%5B::1", "::1:40000", ""}) {
    WsClient ws;
    EXPECT_EQ(ws.Connect(server.Port(), base + target), 400) << target;
  }
  // Allowed, nobody listening: the datagrams go nowhere and the session does not notice.
  WsClient unheard;
  ASSERT_EQ(unheard.Connect(server.Port(), base + "127.0.0.1:40000"), 101);
  EXPECT_GT(stream_all(unheard, pcm), 20u);
  bystander.SendAudio(pcm.substr(pcm.size() / 2));
  bystander.SendText(R"({"type":"end"})");
  const auto msgs = bystander.ReadAll();
  EXPECT_EQ(bystander.CloseCode(), 1000);
  EXPECT_GT(msgs.size(), 20u);
  const auto stats = nlohmann::json::parse(http_get(server.Port(), "/v1/stats").body);
  EXPECT_EQ(stats.at("vmc_refused_total").get<int>(), 2 * 10);  // WsClient asks a declined upgrade twice
  EXPECT_EQ(stats.at("vmc_sessions_total").get<int>(), 1);
}

TEST(VmcSessions, OffByDefaultAndBadListsAreUsageErrors) {
  const fs::path d = fresh_dir("tg_server_vmc", "off");
  const fs::path model = make_test_model(d);
  {
    ServerProcess server("serve --model '" + model.string() + "' --port 0 --no-viewer --threads 1");
    WsClient ws;
    EXPECT_EQ(ws.Connect(server.Port(), "/v1/stream?rate=16000&vmc=127.0.0.1:39539"), 403);
    const auto info = nlohmann::json::parse(http_get(server.Port(), "/v1/info").body);
    EXPECT_FALSE(info.at("vmc").at("enabled").get<bool>());
  }
  const std::string m = "serve --model '" + model.string() + "' --port 0 --no-viewer ";
  const CliRun bad = run_cli(m + "--vmc-allow 'example.org:39539'");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("--vmc-allow entry 'example.org:39539'"), std::string::npos) << bad.err;
  const CliRun map_alone = run_cli(m + "--vmc-map x.json");
  EXPECT_EQ(map_alone.status, 2) << map_alone.err;
  const CliRun missing_map = run_cli(m + "--vmc-allow loopback --vmc-map '" + (d / "none.json").string() + "'");
  EXPECT_NE(missing_map.status, 0);
  EXPECT_NE(missing_map.err.find("none.json"), std::string::npos) << missing_map.err;
}
