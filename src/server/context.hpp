// What every connection of one server shares (Beast/Asio side).
#pragma once
#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "server/beast.hpp"
#include "server/compute.hpp"
#include "server/server.hpp"
#include "server/vmc_allow.hpp"
#include "server/ws_loop.hpp"

namespace transgesture::server {

struct Context {
  Context(const Generator& g, const ServerOptions& o) : gen(g), opt(o) {}
  const Generator& gen;
  ServerOptions opt;
  Stats stats;
  std::unique_ptr<ComputePool> pool;
  std::unique_ptr<asio::thread_pool> offline;  // POST /v1/generate
  std::filesystem::path viewer;                // canonical, or empty
  std::atomic<bool> draining{false};
  std::atomic<int> generate_active{0};
  std::string info_json, skeleton_bvh;
  VmcAllowList vmc_allow;               // empty: sessions may not ask for VMC
  std::optional<HumanoidMap> vmc_map;   // when vmc_allow is not empty
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<WsLoop>> ws_loops;  // one per --io-threads; sessions go round-robin
  std::atomic<size_t> next_loop{0};
};

// A connection that asked for /v1/stream with valid parameters: runs the WebSocket session.
// `early`: bytes read after the request; `vmc`: where the session's frames also go (or null).
void start_ws_session(Context& ctx, beast::tcp_stream&& stream, http::request<http::string_body>&& req,
                      std::string early, const StreamOptions& so, int rate, bool f32,
                      std::unique_ptr<VmcSender> vmc);

// Serves HTTP on a new connection (and hands upgrades to start_ws_session).
void start_http_session(Context& ctx, tcp::socket&& socket);

}  // namespace transgesture::server
