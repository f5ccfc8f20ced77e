// `transgesture serve --model M [--host 127.0.0.1] [--port 8080] [--max-sessions N] [--token T]
//  [--precision P] [--threads N] [--viewer DIR] [--vmc-allow LIST [--vmc-map FILE]] ...`:
//  HTTP + WebSocket server (docs/protocol.md; VMC per session: docs/retarget.md).
#include <cstdlib>

#include "registry.hpp"
#include "server/server.hpp"
#include "transgesture/error.hpp"

namespace {
struct Options {
  std::string model, precision = "fp32", viewer;
  transgesture::server::ServerOptions s;
  bool no_viewer = false;
};

transgesture::cli::Register reg([](CLI::App& app) {
  auto* c = app.add_subcommand("serve", "HTTP + WebSocket server: live gestures for many sessions, the viewer at /");
  auto o = std::make_shared<Options>();
  auto& s = o->s;
  c->add_option("--model,-m", o->model, "Model file (.safetensors)")->required();
  c->add_option("--host", s.host, "Address to bind (default 127.0.0.1; elsewhere without --token warns)");
  c->add_option("--port,-p", s.port, "TCP port (0: any free one, printed)")->check(CLI::Range(0, 65535));
  c->add_option("--max-sessions", s.max_sessions, "Concurrent WebSocket sessions; more get HTTP 503")
      ->check(CLI::Range(1, 1000000));
  c->add_option("--token", s.token,
                "Require this token on /v1/* (Authorization: Bearer T, or ?token=T); also from $TG_SERVE_TOKEN");
  c->add_option("--precision", o->precision, "Weight storage: fp32 | fp16 | int16 | int8");
  c->add_option("--threads,-j", s.threads, "Compute threads (0: one per core)")->check(CLI::Range(0, 256));
  c->add_option("--io-threads", s.io_threads, "Network threads")->check(CLI::Range(1, 64));
  c->add_option("--batch", s.batch, "Streams per batched product")->check(CLI::Range(1, 4096));
  c->add_option("--viewer", o->viewer, "Folder of static files served at / (default: the viewer/ of this build, or PREFIX/share/transgesture/viewer when installed)");
  c->add_flag("--no-viewer", o->no_viewer, "Serve no static files");
  c->add_option("--max-message", s.max_message, "Largest WebSocket message in bytes (more: close 1009)")
      ->check(CLI::Range(size_t(2), size_t(1) << 30));
  c->add_option("--max-upload", s.max_upload, "Largest POST /v1/generate body in bytes (more: 413)")
      ->check(CLI::Range(size_t(1), size_t(1) << 34));
  c->add_option("--max-buffered-frames", s.max_buffered_frames,
                "Frames a session may have waiting for its socket before its input pauses")
      ->check(CLI::Range(1, 1000000));
  c->add_option("--slow-timeout", s.slow_timeout, "Seconds at that bound before the session is closed (4000)")
      ->check(CLI::PositiveNumber);
  c->add_option("--drain-timeout", s.drain_timeout, "Seconds SIGTERM/SIGINT waits for open sessions")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--vmc-allow", s.vmc_allow,
                "VMC targets a session may ask for with ?vmc=HOST:PORT: comma-separated IP:PORT, IP:* (any port), "
                "[IPv6]:PORT, 'loopback' (127.0.0.0/8 and ::1); default none: VMC off");
  c->add_option("--vmc-map", s.vmc_map, "Humanoid map of the model's skeleton for VMC (JSON; default: built in)")
      ->needs("--vmc-allow");
  c->callback([o] {
    using namespace transgesture;
    if (o->s.token.empty())
      if (const char* t = std::getenv("TG_SERVE_TOKEN")) o->s.token = t;
    if (!o->no_viewer) o->s.viewer = o->viewer.empty() ? server::default_viewer_dir() : std::filesystem::path(o->viewer);
    if (o->viewer.empty() && !o->no_viewer && !std::filesystem::is_directory(o->s.viewer)) o->s.viewer.clear();
    GeneratorOptions go;
    go.precision = parse_precision(o->precision);
    const Generator gen = Generator::Load(o->model, go);
    server::run_server(gen, o->s);
  });
});
}  // namespace
