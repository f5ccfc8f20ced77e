// The listener, the threads, /v1/info, and shutdown: SIGTERM/SIGINT stop accepting, end every
// session's input (each gets its remaining frames and done), then return once they are closed.
#include "server/server.hpp"

#include <unistd.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "infer/impl.hpp"
#include "server/context.hpp"
#include "transgesture/error.hpp"

#ifndef TG_BUILD_DIR
#define TG_BUILD_DIR ""
#endif
#ifndef TG_SOURCE_VIEWER
#define TG_SOURCE_VIEWER ""
#endif

namespace fs = std::filesystem;

namespace transgesture::server {

void ServerOptions::Validate() const {
  const auto need = [](bool ok, const std::string& field, const std::string& what) {
    if (!ok) fail("serve." + field, what);
  };
  need(!host.empty(), "host", "is empty");
  need(port >= 0 && port <= 65535, "port", "must be in 0..65535");
  need(max_sessions >= 1, "max_sessions", "must be >= 1");
  need(threads >= 0 && threads <= 256, "threads", "must be in 0..256");
  need(io_threads >= 1 && io_threads <= 64, "io_threads", "must be in 1..64");
  need(batch >= 1 && batch <= 4096, "batch", "must be in 1..4096");
  need(max_message >= 2, "max_message", "must be >= 2 bytes");
  need(max_buffered_frames >= 1, "max_buffered_frames", "must be >= 1");
  need(slow_timeout > 0, "slow_timeout", "must be > 0 s");
  need(drain_timeout >= 0, "drain_timeout", "must be >= 0 s");
  VmcAllowList::Parse(vmc_allow);  // throws naming the entry
  if (!vmc_map.empty() && vmc_allow.empty()) fail("--vmc-map", "needs --vmc-allow (VMC is off without it)");
}

fs::path default_viewer_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && std::string(TG_BUILD_DIR).size() && fs::equivalent(exe.parent_path(), TG_BUILD_DIR, ec))
    return TG_SOURCE_VIEWER;
  return ec ? fs::path() : exe.parent_path().parent_path() / "share" / "transgesture" / "viewer";
}

namespace {

// Whether sessions may ask for VMC (not the allow-list itself: it names the operator's hosts).
nlohmann::json vmc_info(const Context& ctx) {
  nlohmann::json bones = nlohmann::json::array();
  if (ctx.vmc_map)
    for (size_t b = 0; b < human_bones().size(); ++b)
      if (ctx.vmc_map->joint[b] >= 0) bones.push_back(human_bones()[b].name);
  return {{"enabled", !ctx.vmc_allow.Empty()}, {"default_port", kVmcDefaultPort}, {"bones", bones}};
}

std::string info_json(const Generator& gen, const Context& ctx) {
  nlohmann::json joints = nlohmann::json::array(), channels = nlohmann::json::array();
  const Skeleton& sk = gen.GetSkeleton();
  for (int j : gen.PredictedJoints()) joints.push_back(sk.joints[size_t(j)].name);
  for (const Joint& j : sk.joints)
    for (Channel c : j.channels) channels.push_back(j.name + "." + channel_name(c));
  const GeneratorOptions& o = gen.Options();
  nlohmann::json j = {
      {"name", "transgesture"},
      {"version", TRANSGESTURE_VERSION},
      {"joints", joints},
      {"channels", channels},
      {"num_channels", gen.NumChannels()},
      {"fps", gen.FrameRate()},
      {"capture_fps", gen.CaptureFrameRate()},
      {"sample_rate", gen.SampleRate()},
      {"precision", to_string(o.precision)},
      {"latency",
       {{"seconds", gen.LookaheadSeconds()},
        {"feature_lookahead_seconds", double(gen.FeatureLookahead()) / gen.SampleRate()},
        {"lookahead_frames", gen.SmoothingLookahead()},
        {"max_lookahead_frames", gen.SmoothingLookahead()}}},
      {"model",
       {{"output_dim", gen.OutputDim()},
        {"smoothing", o.smoothing},
        {"smoothing_window", o.smoothing ? o.smoothing_window : 1},
        {"smoothing_order", o.smoothing_order},
        {"weight_bytes", gen.WeightBytes()}}},
      {"formats", {"json", "f32"}},
      {"vmc", vmc_info(ctx)},
      {"f32_frame_bytes", 8 + 4 * gen.NumChannels()}};
  return j.dump() + "\n";
}

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(Context& ctx, asio::io_context& ioc, tcp::endpoint ep) : ctx_(ctx), ioc_(ioc), acceptor_(ioc) {
    acceptor_.open(ep.protocol());
    acceptor_.set_option(asio::socket_base::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen(asio::socket_base::max_listen_connections);
  }
  int Port() const { return acceptor_.local_endpoint().port(); }
  void Start() { do_accept(); }
  void Stop() {
    asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      self->acceptor_.close(ec);
    });
  }

 private:
  void do_accept() {
    acceptor_.async_accept(asio::make_strand(ioc_), [self = shared_from_this()](beast::error_code ec, tcp::socket s) {
      if (ec == asio::error::operation_aborted || !self->acceptor_.is_open()) return;
      if (!ec) start_http_session(self->ctx_, std::move(s));
      self->do_accept();
    });
  }
  Context& ctx_;
  asio::io_context& ioc_;
  tcp::acceptor acceptor_;
};

// After a signal: polls until every session and offline job is over (or the drain timeout).
void wait_drained(Context& ctx, asio::io_context& ioc, std::shared_ptr<asio::steady_timer> t,
                  std::chrono::steady_clock::time_point deadline) {
  t->expires_after(std::chrono::milliseconds(20));
  t->async_wait([&ctx, &ioc, t, deadline](beast::error_code) {
    const bool idle = ctx.stats.sessions_active == 0 && ctx.generate_active == 0;
    if (idle || std::chrono::steady_clock::now() > deadline) {
      if (!idle)
        std::fprintf(stderr, "serve: drain timeout, %lld session(s) still open\n",
                     (long long)ctx.stats.sessions_active.load());
      return ioc.stop();
    }
    wait_drained(ctx, ioc, t, deadline);
  });
}

}  // namespace

void run_server(const Generator& gen, const ServerOptions& options) {
  options.Validate();
  Context ctx(gen, options);
  if (ctx.opt.threads == 0) ctx.opt.threads = int(std::max(1u, std::thread::hardware_concurrency()));
  if (!options.viewer.empty()) {
    std::error_code ec;
    ctx.viewer = fs::canonical(options.viewer, ec);
    if (ec || !fs::is_directory(ctx.viewer)) fail("--viewer " + options.viewer.string(), "is not a folder");
  }
  ctx.vmc_allow = VmcAllowList::Parse(options.vmc_allow);
  if (!ctx.vmc_allow.Empty()) ctx.vmc_map = humanoid_map(gen.GetSkeleton(), options.vmc_map, "--vmc-map");
  ctx.info_json = info_json(gen, ctx);
  Motion skel;
  skel.skeleton = gen.GetSkeleton();
  skel.frame_time = 1.0 / gen.FrameRate();
  skel.num_frames = 1;  // the template pose: what every channel the model does not predict holds
  skel.values = detail::Access::impl(gen).template_values;
  ctx.skeleton_bvh = format_bvh(skel);

  asio::io_context ioc(options.io_threads);
  beast::error_code ec;
  const auto addr = asio::ip::make_address(options.host, ec);
  if (ec) fail("--host " + options.host, "is not an IP address");
  std::shared_ptr<Listener> listener;
  try {
    listener = std::make_shared<Listener>(ctx, ioc, tcp::endpoint(addr, uint16_t(options.port)));
  } catch (const boost::system::system_error& e) {
    fail("--port " + std::to_string(options.port), std::string("cannot listen: ") + e.code().message());
  }
  if (!addr.is_loopback() && options.token.empty())
    std::fprintf(stderr, "serve: warning: listening on %s without --token: anyone who can reach it may use it\n",
                 options.host.c_str());
  ctx.pool = std::make_unique<ComputePool>(gen, ctx.opt, ctx.stats);
  ctx.offline = std::make_unique<asio::thread_pool>(size_t(ctx.opt.threads));
  for (int i = 0; i < options.io_threads; ++i) ctx.ws_loops.push_back(std::make_unique<WsLoop>(ctx));

  asio::signal_set signals(ioc, SIGINT, SIGTERM);
  auto drain_timer = std::make_shared<asio::steady_timer>(ioc);
  signals.async_wait([&](beast::error_code e, int sig) {
    if (e) return;
    std::fprintf(stderr, "serve: %s: draining %lld session(s)\n", sig == SIGTERM ? "SIGTERM" : "SIGINT",
                 (long long)ctx.stats.sessions_active.load());
    ctx.draining = true;
    listener->Stop();
    ctx.pool->Drain();
    wait_drained(ctx, ioc, drain_timer,
                 std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(int64_t(1000 * options.drain_timeout)));
  });
  listener->Start();
  std::printf("serve: listening on http://%s:%d (%d compute threads, viewer %s)\n", options.host.c_str(),
              listener->Port(), ctx.opt.threads, ctx.viewer.empty() ? "none" : ctx.viewer.c_str());
  std::fflush(stdout);

  std::vector<std::thread> io;
  for (int i = 1; i < options.io_threads; ++i) io.emplace_back([&] { ioc.run(); });
  ioc.run();
  for (auto& t : io) t.join();
  ctx.pool->Stop();
  ctx.ws_loops.clear();  // after compute: its threads kick the loops
  ctx.offline->join();
  std::fprintf(stderr, "serve: stopped (%lld sessions, %lld frames sent)\n", (long long)ctx.stats.sessions_total.load(),
               (long long)ctx.stats.frames_sent_total.load());
}

}  // namespace transgesture::server
